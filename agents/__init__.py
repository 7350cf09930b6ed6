"""Controllers for CraneWind-v0 (issue #4)."""
