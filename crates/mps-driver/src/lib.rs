//! Scene loading, the semi-implicit MPS time loop, outputs and the command-line driver. (under construction)
