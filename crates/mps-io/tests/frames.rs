//! Round trip of frames and collections through a small independent reader written here: a base64 decoder
//! and a `DataArray` finder, so the tests check the bytes on disk against the VTK XML layout rather than
//! against the writer's own code.

use glam::DVec2;
use mps_core::{NO_BODY, ParticleKind, Particles, PermuteScratch};
use mps_io::{IoError, PvdSeries, write_vtp};
use std::path::{Path, PathBuf};

/// A fresh, empty directory for one test under the system temp directory.
fn scratch_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mps-io-test-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// 50 particles, fluid / wall / dummy mixed, with distinct non-round values in every written field, then
/// reordered so that storage order is not `id` order.
fn sample_particles() -> Particles {
    let mut p = Particles::new();
    for k in 0..50u32 {
        let f = f64::from(k);
        let (kind, body) = match k % 5 {
            0..=2 => (ParticleKind::Fluid, NO_BODY),
            3 => (ParticleKind::Wall, k % 3),
            _ => (ParticleKind::Dummy, 7),
        };
        p.push(
            DVec2::new(0.1 * f + 1.0 / 3.0, -2.5e-3 * f * f),
            DVec2::new((f * 0.7).sin(), -1.0 / (f + 1.0)),
            kind,
            body,
            DVec2::Y,
            0.0,
        );
        let last = p.len() - 1;
        p.pressure[last] = 1000.0 * (f * 0.3).cos() + 1e-9;
        p.number_density[last] = 6.0 + f / 7.0;
    }
    // A fixed scrambling permutation (k -> 17 k mod 50, 17 coprime to 50).
    let order: Vec<u32> = (0..50u32).map(|k| (17 * k) % 50).collect();
    p.permute(&order, &mut PermuteScratch::default());
    assert_ne!(p.id, (0..50).collect::<Vec<u32>>(), "the sample must not be stored in id order");
    p
}

/// Standard base64 decoder (ignores whitespace), independent of the crate's encoder.
fn base64_decode(text: &str) -> Vec<u8> {
    let value = |c: u8| -> u32 {
        match c {
            b'A'..=b'Z' => u32::from(c - b'A'),
            b'a'..=b'z' => u32::from(c - b'a') + 26,
            b'0'..=b'9' => u32::from(c - b'0') + 52,
            b'+' => 62,
            b'/' => 63,
            _ => panic!("invalid base64 character {c:?}"),
        }
    };
    let clean: Vec<u8> = text.bytes().filter(|c| !c.is_ascii_whitespace()).collect();
    assert_eq!(clean.len() % 4, 0, "base64 length must be a multiple of 4");
    let mut out = Vec::new();
    for quad in clean.chunks(4) {
        let pad = quad.iter().filter(|&&c| c == b'=').count();
        let n = quad.iter().take(4 - pad).enumerate().fold(0u32, |n, (i, &c)| n | (value(c) << (18 - 6 * i)));
        let bytes = [(n >> 16) as u8, (n >> 8) as u8, n as u8];
        out.extend_from_slice(&bytes[..3 - pad]);
    }
    out
}

/// Value of attribute `name` in the tag text `tag`.
fn attribute<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let start = tag.find(&key)? + key.len();
    let len = tag[start..].find('"')?;
    Some(&tag[start..start + len])
}

/// A decoded `DataArray`: its `type`, `NumberOfComponents` and payload without the byte-count header.
struct Array {
    ty: String,
    components: usize,
    data: Vec<u8>,
}

/// Finds the `DataArray` named `name` in `xml`, checks `format="binary"` and the 8-byte header, and returns
/// the payload.
fn data_array(xml: &str, name: &str) -> Array {
    let needle = format!("Name=\"{name}\"");
    let hits: Vec<usize> = xml.match_indices(&needle).map(|(i, _)| i).collect();
    assert_eq!(hits.len(), 1, "exactly one DataArray named {name}");
    let open = xml[..hits[0]].rfind("<DataArray").expect("Name inside a DataArray tag");
    let close = open + xml[open..].find('>').unwrap();
    let tag = &xml[open..close];
    assert_eq!(attribute(tag, "format"), Some("binary"), "{name}: format");
    let end = close + xml[close..].find("</DataArray>").unwrap();
    let block = base64_decode(&xml[close + 1..end]);
    assert!(block.len() >= 8, "{name}: block shorter than its UInt64 header");
    let count = u64::from_le_bytes(block[..8].try_into().unwrap());
    assert_eq!(count as usize, block.len() - 8, "{name}: header byte count must equal the payload length");
    Array {
        ty: attribute(tag, "type").unwrap().to_owned(),
        components: attribute(tag, "NumberOfComponents").map_or(1, |c| c.parse().unwrap()),
        data: block[8..].to_vec(),
    }
}

fn f64s(a: &Array) -> Vec<f64> {
    assert_eq!(a.ty, "Float64");
    a.data.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect()
}
fn i64s(a: &Array) -> Vec<i64> {
    assert_eq!(a.ty, "Int64");
    a.data.chunks_exact(8).map(|c| i64::from_le_bytes(c.try_into().unwrap())).collect()
}
fn i32s(a: &Array) -> Vec<i32> {
    assert_eq!(a.ty, "Int32");
    a.data.chunks_exact(4).map(|c| i32::from_le_bytes(c.try_into().unwrap())).collect()
}
fn u32s(a: &Array) -> Vec<u32> {
    assert_eq!(a.ty, "UInt32");
    a.data.chunks_exact(4).map(|c| u32::from_le_bytes(c.try_into().unwrap())).collect()
}
fn u8s(a: &Array) -> Vec<u8> {
    assert_eq!(a.ty, "UInt8");
    a.data.clone()
}

/// Every file (recursively) under `dir`.
fn all_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            out.extend(all_files(&path));
        } else {
            out.push(path);
        }
    }
    out
}

fn assert_no_tmp(dir: &Path) {
    for f in all_files(dir) {
        assert!(!f.to_string_lossy().ends_with(".tmp"), "temporary file left behind: {}", f.display());
    }
}

/// Pins the `.vtp` layout: header attributes, point and vert counts, each array's name, type and component
/// count, and every value bit-exactly (in `id` order), including z = 0, kind codes and body -1 for NO_BODY.
#[test]
fn vtp_round_trips_every_value_exactly() {
    let dir = scratch_dir("roundtrip");
    let p = sample_particles();
    let path = dir.join("frame.vtp");
    write_vtp(&path, 0.125, &p).unwrap();
    let xml = std::fs::read_to_string(&path).unwrap();

    assert!(xml.starts_with("<?xml"));
    let root = &xml[xml.find("<VTKFile").unwrap()..];
    let root = &root[..root.find('>').unwrap()];
    assert_eq!(attribute(root, "type"), Some("PolyData"));
    assert_eq!(attribute(root, "byte_order"), Some("LittleEndian"));
    assert_eq!(attribute(root, "header_type"), Some("UInt64"));
    let piece = &xml[xml.find("<Piece").unwrap()..];
    let piece = &piece[..piece.find('>').unwrap()];
    assert_eq!(attribute(piece, "NumberOfPoints"), Some("50"));
    assert_eq!(attribute(piece, "NumberOfVerts"), Some("50"));

    // Expected values, indexed by id.
    let n = p.len();
    let by_id = |id: usize| p.id.iter().position(|&i| i as usize == id).unwrap();

    let time = data_array(&xml, "TimeValue");
    assert_eq!(f64s(&time), vec![0.125]);

    let points = data_array(&xml, "Points");
    assert_eq!(points.components, 3);
    let velocity = data_array(&xml, "velocity");
    assert_eq!(velocity.components, 3);
    let (points, velocity) = (f64s(&points), f64s(&velocity));
    let pressure = f64s(&data_array(&xml, "pressure"));
    let density = f64s(&data_array(&xml, "number_density"));
    let kind = u8s(&data_array(&xml, "kind"));
    let body = i32s(&data_array(&xml, "body_id"));
    let ids = u32s(&data_array(&xml, "id"));
    for a in [&pressure, &density] {
        assert_eq!(a.len(), n);
    }
    assert_eq!((points.len(), velocity.len(), kind.len(), body.len(), ids.len()), (3 * n, 3 * n, n, n, n));

    for k in 0..n {
        let s = by_id(k);
        assert_eq!(ids[k], k as u32);
        // Bit-exact: to_bits distinguishes -0.0 from 0.0 and would catch any rounding.
        assert_eq!(points[3 * k].to_bits(), p.position[s].x.to_bits(), "x of id {k}");
        assert_eq!(points[3 * k + 1].to_bits(), p.position[s].y.to_bits(), "y of id {k}");
        assert_eq!(points[3 * k + 2].to_bits(), 0f64.to_bits(), "z of id {k}");
        assert_eq!(velocity[3 * k].to_bits(), p.velocity[s].x.to_bits(), "u of id {k}");
        assert_eq!(velocity[3 * k + 1].to_bits(), p.velocity[s].y.to_bits(), "v of id {k}");
        assert_eq!(velocity[3 * k + 2].to_bits(), 0f64.to_bits(), "w of id {k}");
        assert_eq!(pressure[k].to_bits(), p.pressure[s].to_bits(), "pressure of id {k}");
        assert_eq!(density[k].to_bits(), p.number_density[s].to_bits(), "number density of id {k}");
        let expected_kind = match p.kind[s] {
            ParticleKind::Fluid => 0,
            ParticleKind::Wall => 1,
            ParticleKind::Dummy => 2,
        };
        assert_eq!(kind[k], expected_kind, "kind of id {k}");
        let expected_body = if p.body[s] == NO_BODY { -1 } else { p.body[s] as i32 };
        assert_eq!(body[k], expected_body, "body of id {k}");
    }
    // The sample really has all three kinds and both body cases.
    for code in 0..3 {
        assert!(kind.contains(&code));
    }
    assert!(body.contains(&-1) && body.iter().any(|&b| b >= 0));

    let conn = i64s(&data_array(&xml, "connectivity"));
    let offs = i64s(&data_array(&xml, "offsets"));
    assert_eq!(conn, (0..n as i64).collect::<Vec<_>>());
    assert_eq!(offs, (1..=n as i64).collect::<Vec<_>>());
    assert_no_tmp(&dir);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Pins the frame order: two storage orders of the same particles give byte-identical files, and the `id`
/// array is 0..n, so point k is the same particle in every frame whatever the solver's reordering.
#[test]
fn frames_are_written_in_id_order() {
    let dir = scratch_dir("order");
    let scrambled = sample_particles();
    let mut sorted = scrambled.clone();
    let mut order: Vec<u32> = (0..sorted.len() as u32).collect();
    order.sort_by_key(|&k| sorted.id[k as usize]);
    sorted.permute(&order, &mut PermuteScratch::default());
    assert_eq!(sorted.id, (0..50).collect::<Vec<u32>>());

    write_vtp(dir.join("a.vtp"), 1.0, &scrambled).unwrap();
    write_vtp(dir.join("b.vtp"), 1.0, &sorted).unwrap();
    let a = std::fs::read(dir.join("a.vtp")).unwrap();
    let b = std::fs::read(dir.join("b.vtp")).unwrap();
    assert!(a == b, "storage order must not change the file");
    let ids = u32s(&data_array(std::str::from_utf8(&a).unwrap(), "id"));
    assert_eq!(ids, (0..50).collect::<Vec<u32>>());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The `DataSet` entries of a `.pvd`: (timestep, file).
fn pvd_entries(pvd: &str) -> Vec<(f64, String)> {
    pvd.match_indices("<DataSet")
        .map(|(i, _)| {
            let tag = &pvd[i..i + pvd[i..].find("/>").unwrap()];
            (attribute(tag, "timestep").unwrap().parse().unwrap(), attribute(tag, "file").unwrap().to_owned())
        })
        .collect()
}

/// Pins the collection: valid and empty right after `create`, then after each of 3 frames it lists exactly
/// the frames so far with their exact times and zero-padded file names; every listed file exists and
/// carries the same `TimeValue`; no `.tmp` file is left anywhere.
#[test]
fn pvd_lists_every_frame_written_so_far() {
    let dir = scratch_dir("pvd");
    let p = sample_particles();
    let mut series = PvdSeries::create(&dir, "run").unwrap();
    let pvd_path = dir.join("run.pvd");
    assert_eq!(series.pvd_path(), pvd_path);
    let pvd = std::fs::read_to_string(&pvd_path).unwrap();
    assert!(pvd.contains("type=\"Collection\"") && pvd.contains("</VTKFile>"));
    assert!(pvd_entries(&pvd).is_empty());

    let frames = [(0u64, 0.0), (250, 0.1), (1_234_567, 0.1 + 0.2)];
    for (k, &(step, time)) in frames.iter().enumerate() {
        let written = series.write_frame(step, time, &p).unwrap();
        assert_eq!(written, dir.join("frames").join(format!("run_{step:06}.vtp")));
        assert_eq!(series.frame_count(), k + 1);

        let pvd = std::fs::read_to_string(&pvd_path).unwrap();
        assert!(pvd.trim_end().ends_with("</VTKFile>"), "collection complete after frame {k}");
        let entries = pvd_entries(&pvd);
        assert_eq!(entries.len(), k + 1);
        for (&(step, time), (t, file)) in frames.iter().zip(&entries) {
            assert_eq!(t.to_bits(), time.to_bits(), "timestep of step {step} must read back exactly");
            assert_eq!(file, &format!("frames/run_{step:06}.vtp"));
            let frame = std::fs::read_to_string(dir.join(file)).expect("listed frame exists");
            assert_eq!(f64s(&data_array(&frame, "TimeValue")), vec![time]);
        }
        assert_no_tmp(&dir);
    }
    assert_eq!(pvd_entries(&std::fs::read_to_string(&pvd_path).unwrap())[2].1, "frames/run_1234567.vtp");

    // Rewriting a step replaces its entry rather than listing it twice.
    series.write_frame(250, 0.1, &p).unwrap();
    assert_eq!(pvd_entries(&std::fs::read_to_string(&pvd_path).unwrap()).len(), 3);
    assert_no_tmp(&dir);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Pins that zero particles still give a well-formed frame (empty arrays with a zero byte count).
#[test]
fn empty_frame_is_valid() {
    let dir = scratch_dir("empty");
    write_vtp(dir.join("e.vtp"), 0.0, &Particles::new()).unwrap();
    let xml = std::fs::read_to_string(dir.join("e.vtp")).unwrap();
    assert!(xml.contains("NumberOfPoints=\"0\""));
    assert!(data_array(&xml, "Points").data.is_empty());
    assert!(data_array(&xml, "offsets").data.is_empty());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Pins the refusals: inconsistent fields, an out-of-range body, a NaN time and an unusable series name
/// are errors, and leave no file (final or temporary) behind; an unwritable path is an `Io` error naming it.
#[test]
fn bad_input_is_refused_without_writing() {
    let dir = scratch_dir("errors");
    let mut p = sample_particles();
    p.pressure.pop();
    let err = write_vtp(dir.join("x.vtp"), 0.0, &p).unwrap_err();
    assert!(matches!(err, IoError::FieldLength { field: "pressure", len: 49, expected: 50 }), "{err}");

    let mut p = sample_particles();
    p.body[0] = i32::MAX as u32 + 1;
    let err = write_vtp(dir.join("x.vtp"), 0.0, &p).unwrap_err();
    assert!(matches!(err, IoError::BodyOutOfRange { .. }), "{err}");

    let err = write_vtp(dir.join("x.vtp"), f64::NAN, &sample_particles()).unwrap_err();
    assert!(matches!(err, IoError::NonFiniteTime { .. }), "{err}");
    assert!(all_files(&dir).is_empty(), "nothing written for refused input");

    for name in ["", "a/b", "..", "x y", "r&d"] {
        let err = PvdSeries::create(&dir, name).unwrap_err();
        assert!(matches!(err, IoError::InvalidName { .. }), "{name:?}: {err}");
    }

    let missing = dir.join("no-such-dir").join("x.vtp");
    match write_vtp(&missing, 0.0, &sample_particles()).unwrap_err() {
        IoError::Io { path, .. } => assert!(path.starts_with(dir.join("no-such-dir"))),
        other => panic!("expected Io, got {other}"),
    }
    assert!(all_files(&dir).is_empty(), "no .tmp after a failed write");
    std::fs::remove_dir_all(&dir).unwrap();
}
