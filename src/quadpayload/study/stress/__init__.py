"""The stress test (``quadpayload study stress``): each controller pushed along each continuous
condition until it fails (docs/field-study.md, "Pushed until it fails")."""
