//! The self-contained 3D replay page: inline WebGL script, data as base64 of little-endian f32 arrays.

use crate::{heading_marks, ReplayData, Shape, VizError, COMMAND_PATH_COLOUR, LEG_COLOURS, TERRAIN_COLOUR};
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
    let mut meta = json!({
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
    // the ground, only when it is not the plane z = 0 (a flat ground's page is the page without terrain)
    let terrain = data.has_terrain();
    if terrain {
        let boxes: Vec<serde_json::Value> = data
            .terrain
            .iter()
            .map(|b| json!({"center": b.center, "halfExtents": b.half_extents, "rotation": b.rotation}))
            .collect();
        meta["ground"] = json!({"z": data.ground_z, "boxes": boxes, "colour": TERRAIN_COLOUR});
    }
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
    let page = select_terrain(TEMPLATE, terrain);
    Ok(fill(&page, &[("__TITLE__", &title), ("__META__", &meta), ("__BLOBS__", &blobs)]))
}

/// Opens a terrain-only part of the template.
const TERRAIN_OPEN: &str = "/*T*/";
/// Separates a terrain-only part from what replaces it without terrain.
const TERRAIN_ELSE: &str = "/*F*/";
/// Closes a terrain-only part.
const TERRAIN_CLOSE: &str = "/*E*/";

/// The template with its terrain-only parts resolved: `/*T*/WITH/*E*/` gives `WITH` when `terrain` is true
/// and nothing otherwise, `/*T*/WITH/*F*/WITHOUT/*E*/` gives `WITH` or `WITHOUT`. A marker alone on its
/// line is taken away with its line end, so a part may be whole lines; parts do not nest. Without terrain
/// the page is the one drawn before the terrain existed, byte for byte.
fn select_terrain(template: &str, terrain: bool) -> String {
    // the end of the marker at `at`, with its line end if it stands alone on its line
    let past = |s: &str, at: usize, marker: &str| {
        let end = at + marker.len();
        let alone = (at == 0 || s[..at].ends_with('\n')) && s[end..].starts_with('\n');
        if alone {
            end + 1
        } else {
            end
        }
    };
    let mut out = String::with_capacity(template.len());
    let mut rest = template;
    while let Some(open) = rest.find(TERRAIN_OPEN) {
        out.push_str(&rest[..open]);
        let body = past(rest, open, TERRAIN_OPEN);
        let close = body + rest[body..].find(TERRAIN_CLOSE).unwrap_or(rest.len() - body);
        let part = &rest[body..close];
        let (with, without) = match part.find(TERRAIN_ELSE) {
            Some(e) => (&part[..e], &part[past(part, e, TERRAIN_ELSE)..]),
            None => (part, ""),
        };
        out.push_str(if terrain { with } else { without });
        rest = if close < rest.len() { &rest[past(rest, close, TERRAIN_CLOSE)..] } else { "" };
    }
    out.push_str(rest);
    out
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
/// links drawn from their collision primitives at the logged poses, the ground plane at
/// [`ReplayData::ground_z`] with the terrain's static boxes (shaded [`TERRAIN_COLOUR`], legend entry
/// "terrain") if any, the planned footholds (turned by their yaw) on the ground's top surface, CoM and
/// ZMP traces, the commanded path (a thin teal line on the ground with heading marks, legend entry
/// "commanded path") if any, play/pause, time slider, orbit camera (drag) and zoom (wheel); falls back to
/// a 2D top view over a side view where WebGL is missing (the terrain's boxes as outlines in both). Size:
/// about `4/3 * (4 * F * (7 L + 6) + 12 C) + 200 B` bytes of data for F frames, L drawn links, C command
/// path points and B terrain boxes (2000 frames x 20 links: about 1.5 MB). A flat ground (no boxes, plane
/// at 0) writes the page of a trial without terrain, byte for byte.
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

    #[test]
    fn terrain_parts_are_kept_with_terrain_and_left_out_without() {
        let t = "a /*T*/x + /*E*/b;\nc(/*T*/GZ/*F*/0/*E*/);\n/*T*/\nline1\nline2\n/*F*/\nold\n/*E*/\nend\n";
        assert_eq!(select_terrain(t, true), "a x + b;\nc(GZ);\nline1\nline2\nend\n");
        assert_eq!(select_terrain(t, false), "a b;\nc(0);\nold\nend\n");
        assert_eq!(select_terrain("no parts", false), "no parts");
        // the page's template: every part closed, and without terrain nothing of the terrain's code is left
        for terrain in [false, true] {
            let page = select_terrain(TEMPLATE, terrain);
            for m in [TERRAIN_OPEN, TERRAIN_ELSE, TERRAIN_CLOSE] {
                assert!(!page.contains(m), "terrain {terrain}: marker {m} left");
            }
            for name in ["GROUND", "groundZ", "TBOX", "lift("] {
                assert_eq!(page.contains(name), terrain, "terrain {terrain}: {name}");
            }
        }
    }

    fn meta_of(html: &str) -> serde_json::Value {
        let open = "<script type=\"application/json\" id=\"qg-meta\">";
        let at = html.find(open).expect("meta element") + open.len();
        let end = at + html[at..].find("</script>").expect("meta end");
        serde_json::from_str(&html[at..end]).expect("meta JSON")
    }

    #[test]
    fn a_scene_with_one_box_carries_its_geometry_and_a_flat_scene_none() {
        let flat = crate::demo::trial(1.0, 0.01, false, false);
        let html = replay_html_string(&flat).expect("flat page");
        let meta = meta_of(&html);
        assert!(meta.get("ground").is_none(), "flat scene: {:?}", meta.get("ground"));
        assert!(!html.contains("groundZ") && !html.contains("terrain"), "flat page holds terrain code");

        let r = crate::rpy_to_matrix([0.0, 0.0, 0.4]);
        let one = crate::TerrainBox { center: [0.8, 0.6, -0.15], half_extents: [0.2, 0.1, 0.25], rotation: r };
        let d = ReplayData { terrain: vec![one], ground_z: -0.02, ..flat.clone() };
        let html = replay_html_string(&d).expect("page with a box");
        let meta = meta_of(&html);
        let g = &meta["ground"];
        assert_eq!(g["z"], -0.02);
        assert_eq!(g["colour"], serde_json::json!(TERRAIN_COLOUR));
        let boxes = g["boxes"].as_array().expect("boxes");
        assert_eq!(boxes.len(), 1);
        // (serde_json's default float parsing may be an ulp off the shortest form it wrote)
        let same = |v: &serde_json::Value, x: f64| (v.as_f64().expect("number") - x).abs() < 1e-15;
        for k in 0..3 {
            assert!(same(&boxes[0]["center"][k], one.center[k]), "centre {k}: {}", boxes[0]["center"]);
            assert!(same(&boxes[0]["halfExtents"][k], one.half_extents[k]), "half extent {k}");
            for (j, r) in one.rotation[k].iter().enumerate() {
                assert!(same(&boxes[0]["rotation"][k][j], *r), "rotation ({k}, {j})");
            }
        }
        assert!(html.contains("function groundZ(") && html.contains("createTextNode(\"terrain\")"));
        // the robot's part of the page is the same
        assert_eq!(meta["links"], meta_of(&replay_html_string(&flat).expect("flat page"))["links"]);
        // a plane off z = 0 alone is a terrain too
        let low = ReplayData { ground_z: -0.5, ..flat.clone() };
        assert_eq!(meta_of(&replay_html_string(&low).expect("page"))["ground"]["boxes"], serde_json::json!([]));
        // a box that is not a box is refused
        let bad = crate::TerrainBox { half_extents: [0.2, -0.1, 0.25], ..one };
        assert!(replay_html_string(&ReplayData { terrain: vec![bad], ..flat }).is_err());
    }
}
