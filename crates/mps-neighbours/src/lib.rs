//! Cell-list neighbour search with periodic images for MPS particles. (under construction)
