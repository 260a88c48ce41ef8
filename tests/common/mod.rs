//! Helpers shared by the root package's integration tests (each test crate uses some of them).
#![allow(dead_code)]

use std::path::PathBuf;

/// A fresh folder under the system's temp dir, removed when the test passes, kept when it fails.
pub struct Tmp(pub PathBuf);

impl Drop for Tmp {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// `quadgait-<suite>-<pid>-<name>`, created empty.
pub fn tmp(suite: &str, name: &str) -> Tmp {
    let d = std::env::temp_dir().join(format!("quadgait-{suite}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    Tmp(d)
}

/// Split one CSV line (RFC 4180 quotes).
pub fn csv_split(line: &str) -> Vec<String> {
    let (mut out, mut cur, mut quoted, mut chars) = (Vec::new(), String::new(), false, line.chars().peekable());
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(std::mem::take(&mut cur)),
            _ => cur.push(c),
        }
    }
    out.push(cur);
    out
}
