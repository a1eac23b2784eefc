"""Independent engines on the same work: LAMMPS for the Hertz impacts, YADE's own Hertz law for the plugin."""
