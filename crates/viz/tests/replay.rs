//! The replay page's content: size budget, self-containment, embedded data round trip.

use quadgait_viz::{demo, replay_html_string, ReplayData, VizError};

/// Independent base64 decoder (RFC 4648 alphabet, '=' padding).
fn unbase64(s: &str) -> Vec<u8> {
    let val = |c: u8| -> u32 {
        match c {
            b'A'..=b'Z' => u32::from(c - b'A'),
            b'a'..=b'z' => u32::from(c - b'a') + 26,
            b'0'..=b'9' => u32::from(c - b'0') + 52,
            b'+' => 62,
            b'/' => 63,
            _ => panic!("bad base64 char {c}"),
        }
    };
    let b = s.as_bytes();
    assert_eq!(b.len() % 4, 0);
    let mut out = Vec::new();
    for q in b.chunks(4) {
        let pad = q.iter().filter(|&&c| c == b'=').count();
        let n = q.iter().take(4 - pad).enumerate().fold(0u32, |acc, (i, &c)| acc | (val(c) << (18 - 6 * i)));
        let bytes = [(n >> 16) as u8, (n >> 8) as u8, n as u8];
        out.extend_from_slice(&bytes[..3 - pad]);
    }
    out
}

fn element<'a>(html: &'a str, id: &str) -> &'a str {
    let start_tag = format!("id=\"{id}\">");
    let i = html.find(&start_tag).unwrap_or_else(|| panic!("no element {id}")) + start_tag.len();
    let j = html[i..].find("</script>").expect("closing tag") + i;
    &html[i..j]
}

fn f32s(bytes: &[u8]) -> Vec<f32> {
    bytes.chunks(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect()
}

#[test]
fn replay_of_20s_20_bodies_at_100hz_stays_under_5mb() {
    let d = demo::trial(20.0, 0.01, true, true);
    assert!(d.robot.links.len() >= 20);
    assert_eq!(d.frames.len(), 2001);
    let html = replay_html_string(&d).expect("html");
    let drawn = d.robot.links.iter().filter(|l| !l.collisions.is_empty()).count();
    // data bytes: t (4) + poses (28 per drawn link) + com (12) + zmp (8) + zmp flag (1) per frame, base64 4/3
    let f = d.frames.len();
    let expect_data = 4.0 / 3.0 * (f * (4 + 28 * drawn + 12 + 8) + f) as f64;
    let len = html.len() as f64;
    eprintln!("replay size {len} bytes, embedded data {expect_data} bytes");
    assert!(len < 5.0e6, "{len} bytes");
    assert!(len > expect_data && len < expect_data + 60_000.0, "size {len} vs data {expect_data}");
}

#[test]
fn replay_is_self_contained() {
    let html = replay_html_string(&demo::trial(1.0, 0.01, false, false)).expect("html");
    for bad in ["http://", "https://", "src=", "<link", "import ", "fetch("] {
        assert!(!html.contains(bad), "page contains {bad:?}");
    }
    assert!(html.starts_with("<!DOCTYPE html>"));
}

#[test]
fn embedded_poses_and_meta_round_trip() {
    let d = demo::trial(2.0, 0.01, true, true);
    let html = replay_html_string(&d).expect("html");
    let meta: serde_json::Value = serde_json::from_str(element(&html, "qg-meta")).expect("meta is JSON");
    let drawn: Vec<usize> = (0..d.robot.links.len()).filter(|&i| !d.robot.links[i].collisions.is_empty()).collect();
    assert_eq!(meta["frames"], d.frames.len());
    assert_eq!(meta["links"].as_array().map(Vec::len), Some(drawn.len()));
    assert_eq!(meta["fellAt"].as_f64(), d.fell_at);
    assert_eq!(meta["footholds"].as_array().map(Vec::len), Some(d.footholds.len()));
    let pose = f32s(&unbase64(element(&html, "qg-pose")));
    assert_eq!(pose.len(), d.frames.len() * drawn.len() * 7);
    for (fi, f) in d.frames.iter().enumerate().step_by(37) {
        for (k, &li) in drawn.iter().enumerate() {
            let o = (fi * drawn.len() + k) * 7;
            let p = f.poses[li];
            let n = p.rotation.iter().map(|x| x * x).sum::<f32>().sqrt();
            for a in 0..3 {
                assert_eq!(pose[o + a], p.position[a]);
            }
            for a in 0..4 {
                assert!((pose[o + 3 + a] - p.rotation[a] / n).abs() < 1e-6);
            }
        }
    }
    let t = f32s(&unbase64(element(&html, "qg-t")));
    assert!(t.iter().zip(&d.frames).all(|(a, f)| *a == f.t as f32));
    let com = f32s(&unbase64(element(&html, "qg-com")));
    assert_eq!(com[3 * 50 + 2], d.frames[50].com[2] as f32);
}

#[test]
fn title_with_markup_cannot_break_the_page() {
    let mut d = demo::trial(0.5, 0.01, false, false);
    d.title = "</script><script>alert(1)</script> __META__".into();
    d.robot.links[0].name = "</script>__BLOBS__".into();
    let html = replay_html_string(&d).expect("html");
    assert!(!html.contains("<script>alert(1)"));
    // the meta element still parses and keeps the link name verbatim
    let meta: serde_json::Value = serde_json::from_str(element(&html, "qg-meta")).expect("meta JSON");
    assert_eq!(meta["links"][0]["name"], "</script>__BLOBS__");
    assert_eq!(html.matches("id=\"qg-pose\"").count(), 1);
}

/// [`demo::trial`] steered: a commanded path 5 cm to the left of the CoM turning slowly, and footholds
/// turned by 0.3 rad.
fn steered(duration: f64) -> ReplayData {
    let mut d = demo::trial(duration, 0.01, false, false);
    d.command_path = d.frames.iter().step_by(3).map(|f| [f.com[0], f.com[1] + 0.05, 0.1 * f.t]).collect();
    for f in &mut d.footholds {
        f.yaw = 0.3;
    }
    d
}

#[test]
fn command_path_and_foothold_yaw_round_trip_through_serde_and_validate() {
    let d = steered(2.0);
    assert_eq!(d.command_path.len(), 67);
    d.validate().expect("steered data validate");
    let back: ReplayData = serde_json::from_str(&serde_json::to_string(&d).expect("serialise")).expect("parse");
    back.validate().expect("parsed data validate");
    assert_eq!(back.command_path.len(), d.command_path.len());
    for (a, b) in back.command_path.iter().zip(&d.command_path) {
        assert!((0..3).all(|i| (a[i] - b[i]).abs() < 1e-12), "{a:?} vs {b:?}");
    }
    assert!(back.footholds.iter().all(|f| f.yaw == 0.3));
    // JSON written before the fields existed loads: no command path, footholds at yaw 0
    let mut v = serde_json::to_value(&d).expect("to JSON");
    let obj = v.as_object_mut().expect("object");
    obj.remove("command_path");
    for f in obj["footholds"].as_array_mut().expect("footholds") {
        f.as_object_mut().expect("foothold").remove("yaw");
    }
    let old: ReplayData = serde_json::from_value(v).expect("old JSON loads");
    assert!(old.command_path.is_empty() && old.footholds.iter().all(|f| f.yaw == 0.0));
}

#[test]
fn command_path_and_foothold_yaw_are_embedded_in_the_page() {
    let d = steered(2.0);
    let html = replay_html_string(&d).expect("html");
    let meta: serde_json::Value = serde_json::from_str(element(&html, "qg-meta")).expect("meta JSON");
    assert_eq!(meta["commandPoints"], d.command_path.len());
    assert_eq!(meta["footholds"][0]["yaw"].as_f64(), Some(0.3));
    // heading marks: the first at the first point, a chevron with its tip there
    let marks = meta["commandMarks"].as_array().expect("marks");
    assert!(!marks.is_empty());
    let tip = &marks[0][1];
    for a in 0..2 {
        let g = tip[a].as_f64().expect("number");
        assert!((g - d.command_path[0][a]).abs() < 1e-6, "tip[{a}] {g} vs {}", d.command_path[0][a]);
    }
    let cmd = f32s(&unbase64(element(&html, "qg-cmd")));
    assert_eq!(cmd.len(), 3 * d.command_path.len());
    for (i, p) in d.command_path.iter().enumerate() {
        assert_eq!([cmd[3 * i], cmd[3 * i + 1], cmd[3 * i + 2]], p.map(|x| x as f32), "point {i}");
    }
    // without a command path the blob is empty and the count is 0
    let plain = replay_html_string(&demo::trial(1.0, 0.01, false, false)).expect("html");
    assert_eq!(element(&plain, "qg-cmd"), "");
    let meta: serde_json::Value = serde_json::from_str(element(&plain, "qg-meta")).expect("meta JSON");
    assert_eq!(meta["commandPoints"], 0);
    assert_eq!(meta["commandMarks"].as_array().map(Vec::len), Some(0));
    assert_eq!(meta["footholds"][0]["yaw"].as_f64(), Some(0.0));
}

#[test]
fn non_finite_yaw_or_command_path_point_is_refused() {
    let mut yaw = steered(1.0);
    yaw.footholds[2].yaw = f64::NAN;
    let mut inf = steered(1.0);
    inf.footholds[0].yaw = f64::INFINITY;
    let mut path = steered(1.0);
    path.command_path[4][2] = f64::NAN;
    let mut path_xy = steered(1.0);
    path_xy.command_path[0][0] = f64::NEG_INFINITY;
    for (what, d) in [("NaN yaw", yaw), ("infinite yaw", inf), ("NaN path yaw", path), ("infinite path x", path_xy)] {
        assert!(matches!(d.validate(), Err(VizError::Invalid { .. })), "{what}: validate");
        assert!(matches!(replay_html_string(&d), Err(VizError::Invalid { .. })), "{what}: page");
        let r = quadgait_viz::snapshot_image(&d, 2, 1, 200, 100);
        assert!(matches!(r, Err(VizError::Invalid { .. })), "{what}: snapshots");
    }
}
