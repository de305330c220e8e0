//! One particle frame as a VTK XML PolyData file (`.vtp`), inline binary, base64-encoded.

use crate::IoError;
use crate::atomic::write_atomic;
use crate::base64::encode_into;
use mps_core::{NO_BODY, Particles};
use std::fmt::Write as _;
use std::path::Path;

/// Writes `particles` at simulation time `time` (s) to `path` as a binary VTK XML PolyData file.
///
/// Layout (VTK file format version 1.0, `byte_order="LittleEndian"`, `header_type="UInt64"`):
/// - `FieldData`: `TimeValue` (Float64, one value, `time`), which ParaView shows as the time of the frame;
/// - `Points`: `(x, y, 0)` as Float64;
/// - `Verts`: one vertex cell per point, `connectivity` `0..n` and `offsets` `1..=n` (Int64);
/// - `PointData`: `velocity` (3 × Float64, z = 0), `pressure`, `number_density` (Float64), `kind` (UInt8:
///   fluid 0, wall 1, dummy 2), `body_id` (Int32, -1 for `NO_BODY`) and `id` (UInt32).
///
/// Every `DataArray` is `format="binary"`: base64 of an 8-byte little-endian byte count followed by the
/// little-endian values. Particles are written in increasing `id` order (ties in storage order), not
/// storage order, so that point `k` is the same particle in every frame of a run.
///
/// The file is written to `path.tmp`, flushed and renamed over `path`, so `path` is never a partial file.
/// Errors: a `Particles` field of the wrong length, a body id above `i32::MAX` (other than `NO_BODY`) or a
/// non-finite `time` are refused before anything is written; otherwise any file-system failure.
pub fn write_vtp(path: impl AsRef<Path>, time: f64, particles: &Particles) -> Result<(), IoError> {
    write_vtp_with(path, time, particles, &[])
}

/// A further per-particle scalar written as Float64 point data beside the standard fields (for example the
/// vorticity a driver computes for output). `values` is in particle storage order, like the fields of
/// [`Particles`]; the writer reorders it by `id` with the rest.
#[derive(Clone, Copy, Debug)]
pub struct PointField<'a> {
    /// Name of the array in the file: ASCII letters, digits and `_`, not one of the standard names.
    pub name: &'a str,
    /// One value per particle, in storage order.
    pub values: &'a [f64],
}

/// [`write_vtp`] with `extra` scalar point-data arrays after the standard ones.
///
/// Errors: as [`write_vtp`], plus an extra field whose length is not the particle count or whose name is
/// empty, not `[A-Za-z0-9_]`, or one of the standard names.
pub fn write_vtp_with(
    path: impl AsRef<Path>,
    time: f64,
    particles: &Particles,
    extra: &[PointField<'_>],
) -> Result<(), IoError> {
    let xml = vtp_string(time, particles, extra)?;
    write_atomic(path.as_ref(), xml.as_bytes())
}

/// Names the writer uses itself.
const STANDARD_NAMES: [&str; 7] =
    ["velocity", "pressure", "number_density", "kind", "body_id", "id", "Points"];

/// Checks that every field of `particles` has one entry per particle.
fn check_lengths(p: &Particles) -> Result<(), IoError> {
    let expected = p.position.len();
    for (field, len) in [
        ("velocity", p.velocity.len()),
        ("pressure", p.pressure.len()),
        ("number_density", p.number_density.len()),
        ("kind", p.kind.len()),
        ("body", p.body.len()),
        ("id", p.id.len()),
    ] {
        if len != expected {
            return Err(IoError::FieldLength { field, len, expected });
        }
    }
    Ok(())
}

/// Builds the whole `.vtp` document in memory.
fn vtp_string(time: f64, p: &Particles, extra: &[PointField<'_>]) -> Result<String, IoError> {
    if !time.is_finite() {
        return Err(IoError::NonFiniteTime { time });
    }
    check_lengths(p)?;
    for f in extra {
        let valid = !f.name.is_empty()
            && f.name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
            && !STANDARD_NAMES.contains(&f.name);
        if !valid {
            return Err(IoError::InvalidFieldName { name: f.name.to_owned() });
        }
        if f.values.len() != p.len() {
            return Err(IoError::ExtraFieldLength {
                name: f.name.to_owned(),
                len: f.values.len(),
                expected: p.len(),
            });
        }
    }
    let n = p.len();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by_key(|&i| p.id[i]);

    let body_id = order
        .iter()
        .map(|&i| match p.body[i] {
            NO_BODY => Ok(-1),
            b => i32::try_from(b).map_err(|_| IoError::BodyOutOfRange { id: p.id[i], body: p.body[i] }),
        })
        .collect::<Result<Vec<i32>, IoError>>()?;

    // Roughly 4/3 of the raw payload (8+24+24+8+8+1+4+4+8+8 = 97 bytes per particle) plus the markup.
    let mut s = String::with_capacity(n * 132 + 2048);
    s.push_str("<?xml version=\"1.0\"?>\n");
    s.push_str(
        "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n",
    );
    s.push_str("  <PolyData>\n    <FieldData>\n");
    data_array(&mut s, 6, "Float64", "TimeValue", 1, " NumberOfTuples=\"1\"", &time.to_le_bytes());
    s.push_str("    </FieldData>\n");
    let _ = writeln!(
        s,
        "    <Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" \
         NumberOfPolys=\"0\">"
    );

    s.push_str("      <PointData Scalars=\"pressure\" Vectors=\"velocity\">\n");
    let velocity = bytes(order.iter().flat_map(|&i| {
        let v = p.velocity[i];
        [v.x, v.y, 0.0]
    }));
    data_array(&mut s, 8, "Float64", "velocity", 3, "", &velocity);
    let pressure = bytes(order.iter().map(|&i| p.pressure[i]));
    data_array(&mut s, 8, "Float64", "pressure", 1, "", &pressure);
    let density = bytes(order.iter().map(|&i| p.number_density[i]));
    data_array(&mut s, 8, "Float64", "number_density", 1, "", &density);
    let kind: Vec<u8> = order.iter().map(|&i| p.kind[i] as u8).collect();
    data_array(&mut s, 8, "UInt8", "kind", 1, "", &kind);
    data_array(&mut s, 8, "Int32", "body_id", 1, "", &bytes(body_id));
    data_array(&mut s, 8, "UInt32", "id", 1, "", &bytes(order.iter().map(|&i| p.id[i])));
    for f in extra {
        data_array(&mut s, 8, "Float64", f.name, 1, "", &bytes(order.iter().map(|&i| f.values[i])));
    }
    s.push_str("      </PointData>\n");

    s.push_str("      <Points>\n");
    let points = bytes(order.iter().flat_map(|&i| {
        let x = p.position[i];
        [x.x, x.y, 0.0]
    }));
    data_array(&mut s, 8, "Float64", "Points", 3, "", &points);
    s.push_str("      </Points>\n");

    s.push_str("      <Verts>\n");
    data_array(&mut s, 8, "Int64", "connectivity", 1, "", &bytes(0..n as i64));
    data_array(&mut s, 8, "Int64", "offsets", 1, "", &bytes(1..=n as i64));
    s.push_str("      </Verts>\n");

    s.push_str("    </Piece>\n  </PolyData>\n</VTKFile>\n");
    Ok(s)
}

/// Little-endian bytes of a sequence of numbers.
fn bytes<T: LeBytes>(values: impl IntoIterator<Item = T>) -> Vec<u8> {
    let mut out = Vec::new();
    for v in values {
        v.append_le(&mut out);
    }
    out
}

/// Numbers that can be appended to a byte buffer in little-endian order.
trait LeBytes {
    fn append_le(self, out: &mut Vec<u8>);
}

macro_rules! le_bytes {
    ($($t:ty),*) => {$(
        impl LeBytes for $t {
            #[inline]
            fn append_le(self, out: &mut Vec<u8>) {
                out.extend_from_slice(&self.to_le_bytes());
            }
        }
    )*};
}
le_bytes!(f64, i32, u32, i64);

/// Appends one binary `DataArray` element: base64 of the 8-byte little-endian byte count of `data`
/// followed by `data`, as the VTK XML format prescribes for uncompressed inline binary with
/// `header_type="UInt64"`.
/// `extra` holds further attributes (field data needs `NumberOfTuples`; point data takes its count from the
/// piece).
fn data_array(
    s: &mut String,
    indent: usize,
    ty: &str,
    name: &str,
    components: usize,
    extra: &str,
    data: &[u8],
) {
    let _ = write!(
        s,
        "{:indent$}<DataArray type=\"{ty}\" Name=\"{name}\" NumberOfComponents=\"{components}\"{extra} \
         format=\"binary\">\n{:indent$}  ",
        "", ""
    );
    let mut block = Vec::with_capacity(8 + data.len());
    block.extend_from_slice(&(data.len() as u64).to_le_bytes());
    block.extend_from_slice(data);
    encode_into(&block, s);
    let _ = writeln!(s, "\n{:indent$}</DataArray>", "");
}
