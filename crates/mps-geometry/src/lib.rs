//! Fluid lattices, three-layer channel walls and body particles (circle, polygon, signed distance). (under construction)
