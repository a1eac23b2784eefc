"""The contact laws of the study: the numpy reference (brake.py) beside the YADE plugin (Brake.cpp)."""

from .brake import (MAX_OVERLAP_FRACTION, YIELD_CONSTANT, Material, Pair, check_material,
                    pair_types)

__all__ = ["MAX_OVERLAP_FRACTION", "YIELD_CONSTANT", "Material", "Pair", "check_material",
           "pair_types"]
