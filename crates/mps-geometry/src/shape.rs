//! Body shapes described by a signed distance: circles, polygons and the serde-friendly [`Shape`].

use glam::DVec2;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Points on a body surface for pressure integration: the force on the body is
/// `F = -sum_k p(points[k]) normals[k] lengths[k]` (per unit span), with `p` interpolated from the particles.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SurfaceSamples {
    /// Sample points on the surface (m).
    pub points: Vec<DVec2>,
    /// Outward unit normals at the sample points (pointing into the fluid).
    pub normals: Vec<DVec2>,
    /// Length of surface each sample stands for (m); they sum to the perimeter.
    pub lengths: Vec<f64>,
}

impl SurfaceSamples {
    fn push(&mut self, point: DVec2, normal: DVec2, length: f64) {
        self.points.push(point);
        self.normals.push(normal);
        self.lengths.push(length);
    }

    /// Total length of the sampled surface (m): the perimeter.
    pub fn perimeter(&self) -> f64 {
        self.lengths.iter().sum()
    }
}

/// A closed body described by its signed distance function. Implement the three required methods to use
/// any shape with [`crate::add_body`]; the provided methods have generic defaults.
pub trait SignedDistance {
    /// Signed distance from `p` to the surface (m): negative inside the body, zero on the surface,
    /// positive in the fluid.
    fn signed_distance(&self, p: DVec2) -> f64;

    /// Outward unit gradient of the signed distance at `p`: on and outside the surface the outward
    /// normal of the nearest surface point, pointing into the fluid.
    fn normal(&self, p: DVec2) -> DVec2;

    /// Axis-aligned bounding box `(min, max)` of the body (m).
    fn bounding_box(&self) -> (DVec2, DVec2);

    /// A short human-readable description, used in error messages and [`crate::BodyInfo`].
    fn description(&self) -> String {
        "a custom signed-distance shape".to_string()
    }

    /// The shape as a circle, if it is one ([`crate::BodyConstruction::Rings`] needs this).
    fn as_circle(&self) -> Option<Circle> {
        None
    }

    /// The shape as a serialisable [`Shape`], if it is one of the built-in shapes.
    fn to_shape(&self) -> Option<Shape> {
        None
    }

    /// Checks that the shape is usable (positive radius, non-degenerate polygon); returns the reason
    /// otherwise.
    fn validate(&self) -> Result<(), String> {
        let (lo, hi) = self.bounding_box();
        if lo.is_finite() && hi.is_finite() && hi.x > lo.x && hi.y > lo.y {
            Ok(())
        } else {
            Err(format!("bounding box [{lo}, {hi}] is empty or not finite"))
        }
    }

    /// Surface samples with segments no longer than `max_length` (m).
    ///
    /// The generic default needs no parametrisation of the surface: it finds where the surface crosses
    /// the horizontal and vertical lines of a grid of pitch `h = max_length / 2` (by bisection on the signed
    /// distance) and weights each crossing of a horizontal line by `h |n_x|` and of a vertical line by
    /// `h |n_y|`. Since `n_x^2 + n_y^2 = 1` and a horizontal-line crossing stands for `h / |n_x|` of
    /// arc, the weights integrate any smooth function over the surface to first order in `h`.
    /// Circles and polygons override it with exact samples.
    fn surface_samples(&self, max_length: f64) -> SurfaceSamples {
        let h = 0.5 * max_length;
        let (lo, hi) = self.bounding_box();
        let lo = lo - DVec2::splat(h);
        let nx = ((hi.x + h - lo.x) / h).ceil() as usize + 1;
        let ny = ((hi.y + h - lo.y) / h).ceil() as usize + 1;
        let mut out = SurfaceSamples::default();
        let mut bisect = |a: DVec2, b: DVec2, horizontal: bool| {
            let (mut a, mut b) = (a, b);
            let mut sa = self.signed_distance(a);
            for _ in 0..60 {
                let m = 0.5 * (a + b);
                let sm = self.signed_distance(m);
                if (sm < 0.0) == (sa < 0.0) {
                    a = m;
                    sa = sm;
                } else {
                    b = m;
                }
            }
            let p = 0.5 * (a + b);
            let n = self.normal(p);
            let w = if horizontal { h * n.x.abs() } else { h * n.y.abs() };
            if w > 0.0 {
                out.push(p, n, w);
            }
        };
        // Crossings of horizontal lines (segments along x) and of vertical lines (segments along y).
        for j in 0..ny {
            for i in 0..nx {
                let p = lo + DVec2::new(i as f64, j as f64) * h;
                let s = self.signed_distance(p) < 0.0;
                let px = p + DVec2::new(h, 0.0);
                if (self.signed_distance(px) < 0.0) != s {
                    bisect(p, px, true);
                }
                let py = p + DVec2::new(0.0, h);
                if (self.signed_distance(py) < 0.0) != s {
                    bisect(p, py, false);
                }
            }
        }
        out
    }
}

/// A circle.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Circle {
    /// Centre (m).
    pub center: DVec2,
    /// Radius (m).
    pub radius: f64,
}

impl Circle {
    /// A circle of centre `center` (m) and radius `radius` (m).
    pub fn new(center: DVec2, radius: f64) -> Self {
        Self { center, radius }
    }
}

impl SignedDistance for Circle {
    fn signed_distance(&self, p: DVec2) -> f64 {
        (p - self.center).length() - self.radius
    }

    fn normal(&self, p: DVec2) -> DVec2 {
        (p - self.center).try_normalize().unwrap_or(DVec2::X)
    }

    fn bounding_box(&self) -> (DVec2, DVec2) {
        (self.center - DVec2::splat(self.radius), self.center + DVec2::splat(self.radius))
    }

    fn description(&self) -> String {
        format!("a circle of radius {} m centred at {}", self.radius, self.center)
    }

    fn as_circle(&self) -> Option<Circle> {
        Some(*self)
    }

    fn to_shape(&self) -> Option<Shape> {
        Some(Shape::Circle { center: self.center, radius: self.radius })
    }

    fn validate(&self) -> Result<(), String> {
        if !self.center.is_finite() {
            return Err(format!("circle center = {} is not finite", self.center));
        }
        if !(self.radius.is_finite() && self.radius > 0.0) {
            return Err(format!("circle radius = {} must be a positive finite length (m)", self.radius));
        }
        Ok(())
    }

    /// `N` equal arcs, `N` the smallest multiple of 4 with arc length `<= max_length` (at least 16), the
    /// first sample at angle 0 (the rear point) so that the samples are symmetric about both axes.
    fn surface_samples(&self, max_length: f64) -> SurfaceSamples {
        let perimeter = 2.0 * PI * self.radius;
        let n = ((perimeter / max_length / 4.0).ceil() as usize * 4).max(16);
        let mut out = SurfaceSamples::default();
        for k in 0..n {
            let theta = 2.0 * PI * k as f64 / n as f64;
            let normal = DVec2::new(theta.cos(), theta.sin());
            out.push(self.center + self.radius * normal, normal, perimeter / n as f64);
        }
        out
    }
}

/// A closed polygon, vertices in either orientation (the last vertex connects back to the first).
/// Signed distance is exact: the distance to the nearest edge, negative inside by a crossing-number
/// test. Self-intersecting polygons are not rejected, but their inside is then the even-odd region.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Polygon {
    /// Vertices (m), at least three.
    pub vertices: Vec<DVec2>,
}

impl Polygon {
    /// A polygon through `vertices` (m).
    pub fn new(vertices: Vec<DVec2>) -> Self {
        Self { vertices }
    }

    /// An axis-aligned rectangle of centre `center` and full side lengths `size` (m).
    pub fn rectangle(center: DVec2, size: DVec2) -> Self {
        let h = 0.5 * size;
        Self::new(vec![
            center + DVec2::new(-h.x, -h.y),
            center + DVec2::new(h.x, -h.y),
            center + DVec2::new(h.x, h.y),
            center + DVec2::new(-h.x, h.y),
        ])
    }
}

/// Twice the signed area (positive counter-clockwise).
fn twice_area(v: &[DVec2]) -> f64 {
    (0..v.len()).map(|k| v[k].perp_dot(v[(k + 1) % v.len()])).sum()
}

/// Outward unit normal of edge `a -> b` for a polygon of orientation sign `orientation` (+1 CCW).
fn edge_normal(a: DVec2, b: DVec2, orientation: f64) -> DVec2 {
    let t = (b - a).normalize_or_zero();
    DVec2::new(t.y, -t.x) * orientation
}

/// Nearest point on the polygon boundary to `p`: (distance, nearest point, edge index).
fn nearest_on_polygon(v: &[DVec2], p: DVec2) -> (f64, DVec2, usize) {
    let mut best = (f64::INFINITY, p, 0);
    for k in 0..v.len() {
        let a = v[k];
        let b = v[(k + 1) % v.len()];
        let ab = b - a;
        let len2 = ab.length_squared();
        let t = if len2 > 0.0 { ((p - a).dot(ab) / len2).clamp(0.0, 1.0) } else { 0.0 };
        let q = a + t * ab;
        let d = (p - q).length();
        if d < best.0 {
            best = (d, q, k);
        }
    }
    best
}

/// Even-odd crossing test.
fn inside_polygon(v: &[DVec2], p: DVec2) -> bool {
    let mut inside = false;
    let n = v.len();
    let mut j = n - 1;
    for i in 0..n {
        let (a, b) = (v[i], v[j]);
        if (a.y > p.y) != (b.y > p.y) {
            let x = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
            if p.x < x {
                inside = !inside;
            }
        }
        j = i;
    }
    inside
}

fn polygon_signed_distance(v: &[DVec2], p: DVec2) -> f64 {
    let (d, _, _) = nearest_on_polygon(v, p);
    if inside_polygon(v, p) { -d } else { d }
}

fn polygon_normal(v: &[DVec2], p: DVec2) -> DVec2 {
    let (d, q, k) = nearest_on_polygon(v, p);
    let orientation = twice_area(v).signum();
    let scale = v.iter().fold(0.0f64, |m, x| m.max(x.abs().max_element())).max(1.0);
    if d <= 1e-12 * scale {
        return edge_normal(v[k], v[(k + 1) % v.len()], orientation);
    }
    let dir = (p - q) / d;
    if inside_polygon(v, p) { -dir } else { dir }
}

fn polygon_bounding_box(v: &[DVec2]) -> (DVec2, DVec2) {
    v.iter().fold((DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)), |(lo, hi), &x| {
        (lo.min(x), hi.max(x))
    })
}

fn polygon_validate(v: &[DVec2]) -> Result<(), String> {
    if v.len() < 3 {
        return Err(format!("polygon vertices has {} entries; give at least 3", v.len()));
    }
    if let Some(x) = v.iter().find(|x| !x.is_finite()) {
        return Err(format!("polygon vertex {x} is not finite"));
    }
    let (lo, hi) = polygon_bounding_box(v);
    let scale = (hi - lo).max_element();
    let area = twice_area(v).abs();
    if area.is_nan() || area <= 1e-12 * scale * scale {
        return Err("polygon vertices enclose zero area; give a closed outline".to_string());
    }
    Ok(())
}

/// Each edge split into `ceil(len / max_length)` equal segments, sampled at their midpoints.
fn polygon_samples(v: &[DVec2], max_length: f64) -> SurfaceSamples {
    let orientation = twice_area(v).signum();
    let mut out = SurfaceSamples::default();
    for k in 0..v.len() {
        let a = v[k];
        let b = v[(k + 1) % v.len()];
        let len = (b - a).length();
        if len == 0.0 {
            continue;
        }
        let n = (len / max_length).ceil().max(1.0) as usize;
        let normal = edge_normal(a, b, orientation);
        for m in 0..n {
            let t = (m as f64 + 0.5) / n as f64;
            out.push(a + t * (b - a), normal, len / n as f64);
        }
    }
    out
}

impl SignedDistance for Polygon {
    fn signed_distance(&self, p: DVec2) -> f64 {
        polygon_signed_distance(&self.vertices, p)
    }

    fn normal(&self, p: DVec2) -> DVec2 {
        polygon_normal(&self.vertices, p)
    }

    fn bounding_box(&self) -> (DVec2, DVec2) {
        polygon_bounding_box(&self.vertices)
    }

    fn description(&self) -> String {
        format!("a polygon of {} vertices", self.vertices.len())
    }

    fn to_shape(&self) -> Option<Shape> {
        Some(Shape::Polygon { vertices: self.vertices.clone() })
    }

    fn validate(&self) -> Result<(), String> {
        polygon_validate(&self.vertices)
    }

    fn surface_samples(&self, max_length: f64) -> SurfaceSamples {
        polygon_samples(&self.vertices, max_length)
    }
}

/// A built-in shape, as written in scene files. Unknown fields are rejected.
///
/// JSON: `{"Circle": {"center": [5.5, 2.1], "radius": 0.5}}`,
/// `{"Polygon": {"vertices": [[0, 0], [1, 0], [1, 1]]}}`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Shape {
    /// A circle of centre `center` (m) and radius `radius` (m).
    Circle {
        /// Centre (m).
        center: DVec2,
        /// Radius (m).
        radius: f64,
    },
    /// A closed polygon (either orientation).
    Polygon {
        /// Vertices (m).
        vertices: Vec<DVec2>,
    },
}

impl From<Circle> for Shape {
    fn from(c: Circle) -> Self {
        Shape::Circle { center: c.center, radius: c.radius }
    }
}

impl From<Polygon> for Shape {
    fn from(p: Polygon) -> Self {
        Shape::Polygon { vertices: p.vertices }
    }
}

impl SignedDistance for Shape {
    fn signed_distance(&self, p: DVec2) -> f64 {
        match self {
            Shape::Circle { center, radius } => Circle::new(*center, *radius).signed_distance(p),
            Shape::Polygon { vertices } => polygon_signed_distance(vertices, p),
        }
    }

    fn normal(&self, p: DVec2) -> DVec2 {
        match self {
            Shape::Circle { center, radius } => Circle::new(*center, *radius).normal(p),
            Shape::Polygon { vertices } => polygon_normal(vertices, p),
        }
    }

    fn bounding_box(&self) -> (DVec2, DVec2) {
        match self {
            Shape::Circle { center, radius } => Circle::new(*center, *radius).bounding_box(),
            Shape::Polygon { vertices } => polygon_bounding_box(vertices),
        }
    }

    fn description(&self) -> String {
        match self {
            Shape::Circle { center, radius } => Circle::new(*center, *radius).description(),
            Shape::Polygon { vertices } => format!("a polygon of {} vertices", vertices.len()),
        }
    }

    fn as_circle(&self) -> Option<Circle> {
        match self {
            Shape::Circle { center, radius } => Some(Circle::new(*center, *radius)),
            Shape::Polygon { .. } => None,
        }
    }

    fn to_shape(&self) -> Option<Shape> {
        Some(self.clone())
    }

    fn validate(&self) -> Result<(), String> {
        match self {
            Shape::Circle { center, radius } => Circle::new(*center, *radius).validate(),
            Shape::Polygon { vertices } => polygon_validate(vertices),
        }
    }

    fn surface_samples(&self, max_length: f64) -> SurfaceSamples {
        match self {
            Shape::Circle { center, radius } => Circle::new(*center, *radius).surface_samples(max_length),
            Shape::Polygon { vertices } => polygon_samples(vertices, max_length),
        }
    }
}
