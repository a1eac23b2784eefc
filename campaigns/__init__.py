"""Campaigns: grids of P0 x u_p x law x seed (NAME.toml) and their expansion (grid.py)."""
