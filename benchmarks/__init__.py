"""Benchmarks: LAMMPS peer and packing generation (not part of the installed package)."""
