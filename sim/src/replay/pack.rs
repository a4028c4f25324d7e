//! A [`Track`] as the page's JSON: scalars per step as arrays, the bulky series (sphere
//! centres, plans, points) as base64 of little-endian `Float32` (positions to well under a
//! micrometre) or, for the sensed points, `Int16` centimetres. The states stay JSON numbers,
//! exact, so that the page's forward kinematics starts from the very state of the run.

use base64::Engine;
use serde_json::{json, Value};

use super::{Frame, Track};

/// Sensed points are drawn at this resolution (m): one point per cell of this edge and frame.
pub const SENSED_CELL: f64 = 0.02;

/// `values` as base64 of little-endian `f32`.
fn f32s(values: impl Iterator<Item = f64>) -> String {
    let bytes: Vec<u8> = values.flat_map(|v| (v as f32).to_le_bytes()).collect();
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

/// Points as `f32` triples, with each frame's count.
fn points(frames: &[Frame], of: impl Fn(&Frame) -> &[[f64; 3]]) -> Value {
    let counts: Vec<usize> = frames.iter().map(|f| of(f).len()).collect();
    let data = f32s(frames.iter().flat_map(|f| of(f).iter().flatten().copied()));
    json!({ "count": counts, "data": data })
}

/// The sensed points of each frame that has any, one per [`SENSED_CELL`] cell, in `i16`
/// centimetres (±327 m; farther points are left out).
fn sensed(frames: &[Frame]) -> Value {
    let (mut steps, mut counts, mut bytes) = (Vec::new(), Vec::new(), Vec::new());
    let mut seen = std::collections::HashSet::new();
    for (k, f) in frames.iter().enumerate().filter(|(_, f)| !f.sensed.is_empty()) {
        seen.clear();
        let mut n = 0usize;
        for p in &f.sensed {
            let cell = p.map(|v| (v / SENSED_CELL).floor());
            let cm = p.map(|v| (v * 100.0).round());
            if cm.iter().any(|v| v.is_nan() || v.abs() > f64::from(i16::MAX))
                || !seen.insert(cell.map(|c| c as i64))
            {
                continue;
            }
            for v in cm {
                bytes.extend_from_slice(&(v as i16).to_le_bytes());
            }
            n += 1;
        }
        steps.push(k);
        counts.push(n);
    }
    let data = base64::engine::general_purpose::STANDARD.encode(bytes);
    json!({ "step": steps, "count": counts, "data": data })
}

/// A finite value, or `null` (JSON has no infinity).
fn finite(v: f64) -> Value {
    if v.is_finite() {
        json!(v)
    } else {
        Value::Null
    }
}

/// The track's JSON.
pub(super) fn track(t: &Track) -> Value {
    let f = &t.frames;
    let plan_len = f.first().map_or(0, |f| f.plan_base.len().max(f.plan_ee.len()));
    let ee = f.iter().any(|f| f.ee.is_some());
    json!({
        "name": t.name,
        "dt": t.dt,
        "steps": f.len(),
        "t": f.iter().map(|f| f.t).collect::<Vec<_>>(),
        "x": f.iter().map(|f| &f.x).collect::<Vec<_>>(),
        "solve_ms": f.iter().map(|f| f.solve_time * 1e3).collect::<Vec<_>>(),
        "newton": f.iter().map(|f| f.iterations).collect::<Vec<_>>(),
        "status": f.iter().map(|f| f.status.as_str()).collect::<Vec<_>>(),
        "clearance": f.iter().map(|f| finite(f.clearance)).collect::<Vec<_>>(),
        "ee": if ee { Value::String(f32s(f.iter().flat_map(|f| f.ee.unwrap_or([f64::NAN; 3])))) } else { Value::Null },
        "spheres": points(f, |f| &f.spheres),
        "plan_stages": plan_len,
        "plan_base": points(f, |f| &f.plan_base),
        "plan_ee": points(f, |f| &f.plan_ee),
        "sensed": sensed(f),
        "used": points(f, |f| &f.used),
    })
}
