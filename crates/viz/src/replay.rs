//! The self-contained 3D replay page: inline WebGL script, data as base64 of little-endian f32 arrays.

use crate::{heading_marks, ReplayData, Shape, VizError, COMMAND_PATH_COLOUR, LEG_COLOURS};
use serde_json::json;
use std::path::Path;

const TEMPLATE: &str = include_str!("replay.html");

/// Standard base64 (RFC 4648, with `=` padding) of `bytes`.
pub(crate) fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for c in bytes.chunks(3) {
        let b = [c[0], *c.get(1).unwrap_or(&0), *c.get(2).unwrap_or(&0)];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        out.push(char::from(A[(n >> 18) as usize & 63]));
        out.push(char::from(A[(n >> 12) as usize & 63]));
        out.push(if c.len() > 1 { char::from(A[(n >> 6) as usize & 63]) } else { '=' });
        out.push(if c.len() > 2 { char::from(A[n as usize & 63]) } else { '=' });
    }
    out
}

fn f32_le(v: impl IntoIterator<Item = f32>) -> Vec<u8> {
    v.into_iter().flat_map(f32::to_le_bytes).collect()
}

/// Escapes text for HTML element content and attribute values.
fn html_escape(s: &str) -> String {
    s.chars()
        .map(|c| match c {
            '&' => "&amp;".to_string(),
            '<' => "&lt;".to_string(),
            '>' => "&gt;".to_string(),
            '"' => "&quot;".to_string(),
            '\'' => "&#39;".to_string(),
            c => c.to_string(),
        })
        .collect()
}

fn blob(id: &str, bytes: &[u8]) -> String {
    // base64 holds no '<', so it cannot end the script element early
    format!("<script type=\"application/octet-stream\" id=\"{id}\">{}</script>\n", base64(bytes))
}

/// The replay page as a string (see [`write_replay_html`]).
pub fn replay_html_string(data: &ReplayData) -> Result<String, VizError> {
    data.validate()?;
    // Only links with collision primitives are drawn, so only their poses are embedded.
    let drawn: Vec<usize> =
        (0..data.robot.links.len()).filter(|&i| !data.robot.links[i].collisions.is_empty()).collect();
    let links: Vec<serde_json::Value> = drawn
        .iter()
        .map(|&i| {
            let l = &data.robot.links[i];
            let cols: Vec<serde_json::Value> = l
                .collisions
                .iter()
                .map(|c| match c.shape {
                    Shape::Box { size } => json!({"shape": "box", "size": size, "xyz": c.xyz, "rpy": c.rpy}),
                    Shape::Cylinder { radius, length } => {
                        json!({"shape": "cylinder", "radius": radius, "length": length, "xyz": c.xyz, "rpy": c.rpy})
                    }
                    Shape::Sphere { radius } => {
                        json!({"shape": "sphere", "radius": radius, "xyz": c.xyz, "rpy": c.rpy})
                    }
                })
                .collect();
            json!({"name": l.name, "collisions": cols})
        })
        .collect();
    let footholds: Vec<serde_json::Value> = data
        .footholds
        .iter()
        .map(|f| json!({"leg": f.leg, "xy": f.xy, "side": f.side, "yaw": f.yaw, "tTouchdown": f.t_touchdown}))
        .collect();
    // heading marks of the commanded path, [[x, y] left wing, tip, right wing] (m), placed here so that
    // both renderers of the page and the snapshots agree
    let marks: Vec<[[f32; 2]; 3]> =
        heading_marks(&data.command_path).iter().map(|m| m.map(|p| p.map(|x| x as f32))).collect();
    let meta = json!({
        "title": data.title,
        "dt": data.dt,
        "frames": data.frames.len(),
        "links": links,
        "footholds": footholds,
        "fellAt": data.fell_at,
        "legColours": LEG_COLOURS,
        "legNames": crate::LEG_NAMES,
        "commandPoints": data.command_path.len(),
        "commandColour": COMMAND_PATH_COLOUR,
        "commandMarks": marks,
    });
    // '<' occurs in JSON only inside strings; as \u003c it can neither close the script element nor
    // open a "<!--" / "<script" escape state (still the same JSON value).
    let meta = meta.to_string().replace('<', "\\u003c");

    let t = f32_le(data.frames.iter().map(|f| f.t as f32));
    let pose = f32_le(data.frames.iter().flat_map(|f| {
        drawn.iter().flat_map(move |&i| {
            let p = f.poses[i];
            let q = p.rotation;
            let n = q.iter().map(|x| x * x).sum::<f32>().sqrt();
            [p.position[0], p.position[1], p.position[2], q[0] / n, q[1] / n, q[2] / n, q[3] / n]
        })
    }));
    let com = f32_le(data.frames.iter().flat_map(|f| f.com.map(|x| x as f32)));
    let zmp = f32_le(data.frames.iter().flat_map(|f| {
        let z = f.zmp.unwrap_or([0.0, 0.0]);
        [z[0] as f32, z[1] as f32]
    }));
    let zok: Vec<u8> = data.frames.iter().map(|f| u8::from(f.zmp.is_some())).collect();
    let cmd = f32_le(data.command_path.iter().flat_map(|p| p.map(|x| x as f32)));
    let blobs = [
        blob("qg-t", &t),
        blob("qg-pose", &pose),
        blob("qg-com", &com),
        blob("qg-zmp", &zmp),
        blob("qg-zok", &zok),
        blob("qg-cmd", &cmd),
    ]
    .concat();
    let title = html_escape(&data.title);
    Ok(fill(TEMPLATE, &[("__TITLE__", &title), ("__META__", &meta), ("__BLOBS__", &blobs)]))
}

/// Replaces every placeholder of `template` (only in the template, never inside a substituted value).
fn fill(template: &str, subs: &[(&str, &str)]) -> String {
    let mut out = String::with_capacity(template.len() + subs.iter().map(|s| s.1.len()).sum::<usize>());
    let mut rest = template;
    loop {
        let next = subs.iter().filter_map(|(k, v)| rest.find(k).map(|at| (at, *k, *v))).min_by_key(|x| x.0);
        match next {
            Some((at, k, v)) => {
                out.push_str(&rest[..at]);
                out.push_str(v);
                rest = &rest[at + k.len()..];
            }
            None => {
                out.push_str(rest);
                return out;
            }
        }
    }
}

/// Writes ONE self-contained HTML file that replays the trial in 3D (WebGL, inline script, no network):
/// links drawn from their collision primitives at the logged poses, ground with the planned footholds
/// (turned by their yaw), CoM and ZMP traces, the commanded path (a thin teal line on the ground with
/// heading marks, legend entry "commanded path") if any, play/pause, time slider, orbit camera (drag)
/// and zoom (wheel); falls back to a 2D top view where WebGL is missing. Size: about
/// `4/3 * (4 * F * (7 L + 6) + 12 C)` bytes of data for F frames, L drawn links and C command path
/// points (2000 frames x 20 links: about 1.5 MB).
pub fn write_replay_html(path: impl AsRef<Path>, data: &ReplayData) -> Result<(), VizError> {
    let html = replay_html_string(data)?;
    let p = path.as_ref();
    std::fs::write(p, html).map_err(|e| VizError::Io { path: p.display().to_string(), source: e })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc4648_vectors() {
        // RFC 4648 section 10 test vectors
        let cases = [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ];
        for (i, o) in cases {
            assert_eq!(base64(i.as_bytes()), o, "input {i:?}");
        }
        assert_eq!(base64(&[0xff, 0xfe, 0xfd]), "//79");
    }

    #[test]
    fn fill_does_not_expand_placeholders_inside_values() {
        let out = fill("<t>__A__</t>__B__", &[("__A__", "__B__"), ("__B__", "x")]);
        assert_eq!(out, "<t>__B__</t>x");
    }

    #[test]
    fn html_escape_neutralises_markup() {
        assert_eq!(html_escape("<a href=\"x\">&'"), "&lt;a href=&quot;x&quot;&gt;&amp;&#39;");
    }
}
