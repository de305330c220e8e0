//! Assembly and preconditioned conjugate-gradient solution of the MPS pressure Poisson equation (Eq. 8). (under construction)
