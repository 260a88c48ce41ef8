//! The replay page's content: size budget, self-containment, embedded data round trip.

use quadgait_viz::{demo, replay_html_string};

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
