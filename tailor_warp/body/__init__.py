"""Body stage: Anny parametric bodies in our convention (meters, Y up, facing +Z, feet on y = 0)."""
