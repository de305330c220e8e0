//! Force-signal analysis: zero-phase filtering, transient removal, Strouhal number from the lift spectrum. (under construction)
