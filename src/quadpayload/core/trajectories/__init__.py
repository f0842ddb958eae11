"""The leader's trajectories, one module each (its section, its parameter bundle, its compiled
function), and their contract and registry (:mod:`.base`)."""
