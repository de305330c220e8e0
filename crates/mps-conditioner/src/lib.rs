//! Recirculation flow conditioner (Eqs. 10-13) and warm-up acceleration (section 3.3). (under construction)
