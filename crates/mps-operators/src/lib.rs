//! MPS particle-interaction operators: number density, gradient, divergence, Laplacian (Eqs. 3-7). (under construction)
