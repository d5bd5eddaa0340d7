"""The 747 plant: effector table, aero data, mass model, JSBSim FDM, trim, faults, FDI and the
onboard rate model. Imports no other part of the package (only the package root's
dependency-free ``ftfc_gym._config`` and ``ftfc_gym.units``)."""
