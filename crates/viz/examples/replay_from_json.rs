//! Renders a `ReplayData` saved as JSON (serde form of the crate's types) into a replay page and a
//! snapshot strip: `cargo run -p quadgait-viz --release --example replay_from_json -- log.json out_dir`.

use quadgait_viz::{render_snapshots, write_replay_html, ReplayData, VizError};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let (Some(input), Some(out)) = (args.next(), args.next()) else {
        return Err("usage: replay_from_json <log.json> <out_dir>".into());
    };
    let data: ReplayData = serde_json::from_str(&std::fs::read_to_string(&input)?)?;
    let out = std::path::PathBuf::from(out);
    std::fs::create_dir_all(&out)?;
    write_replay_html(out.join("replay.html"), &data)?;
    render_snapshots(out.join("snapshots.png"), &data, 3, 2, 1200, 600).map_err(|e: VizError| e.to_string())?;
    println!("wrote {}", out.display());
    Ok(())
}
