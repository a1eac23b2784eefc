"""Analysis of recorded runs: front profiles and speeds, energies, contacts, bounds, figures."""
