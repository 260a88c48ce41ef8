//! Writes every picture of quadgait-viz for a synthetic trial into a folder:
//! `cargo run -p quadgait-viz --release --example viz_demo -- <out_dir>`.

use quadgait_viz::{demo, plot_plan_time, plot_plan_xy, plot_sweep, render_snapshots, write_replay_html};
use quadgait_viz::{SweepPlot, SweepPoint, VizError};

fn main() -> Result<(), VizError> {
    let out = std::path::PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "viz_demo_out".into()));
    std::fs::create_dir_all(&out).map_err(|e| VizError::Io { path: out.display().to_string(), source: e })?;
    let stand = demo::trial(20.0, 0.01, true, false);
    let fall = demo::trial(20.0, 0.01, true, true);
    write_replay_html(out.join("replay.html"), &stand)?;
    write_replay_html(out.join("replay_fall.html"), &fall)?;
    render_snapshots(out.join("snapshots.png"), &stand, 3, 2, 1200, 600)?;
    render_snapshots(out.join("snapshots_fall.png"), &fall, 3, 2, 1200, 600)?;
    let plan = demo::plan(8.0, 0.01);
    plot_plan_xy(out.join("plan_xy.png"), &plan)?;
    plot_plan_time(out.join("plan_time.png"), &plan)?;
    // steering: footholds and ZMP squares turned with the body, the commanded path drawn with them
    plot_plan_xy(out.join("plan_xy_turning.png"), &demo::turning_plan(8.0, 0.01, 0.15))?;
    // a trial that walks straight while its command turns away: the commanded path beside the CoM trace
    let mut steered = demo::trial(8.0, 0.01, true, false);
    steered.command_path = (0..=800).map(|k| demo::arc_pose(0.01 * f64::from(k), 0.1)).collect();
    write_replay_html(out.join("replay_command.html"), &steered)?;
    render_snapshots(out.join("snapshots_command.png"), &steered, 3, 2, 1200, 600)?;
    // terrain: static boxes beside the path, drawn in the terrain's colour
    let rough = quadgait_viz::ReplayData { terrain: demo::terrain(), ..demo::trial(8.0, 0.01, true, false) };
    write_replay_html(out.join("replay_terrain.html"), &rough)?;
    render_snapshots(out.join("snapshots_terrain.png"), &rough, 3, 2, 1200, 600)?;
    let mut pts = Vec::new();
    for i in 0..6 {
        for j in 0..5 {
            let (a, b) = (0.05 + 0.03 * f64::from(i), 0.4 + 0.1 * f64::from(j));
            pts.push(SweepPoint {
                values: vec![a, b],
                distance: 20.0 * a,
                fell: a > 0.15 && b < 0.6,
                passed: Some(a < 0.1),
            });
        }
    }
    let two = SweepPlot {
        title: "sweep: step length x step time".into(),
        keys: vec!["step length [m]".into(), "step time [s]".into()],
        points: pts.clone(),
    };
    plot_sweep(out.join("sweep2.png"), &two)?;
    let one = SweepPlot {
        title: "sweep: step length".into(),
        keys: vec!["step length [m]".into()],
        points: pts
            .iter()
            .filter(|p| p.values[1] == 0.5)
            .map(|p| SweepPoint { values: vec![p.values[0]], ..p.clone() })
            .collect(),
    };
    plot_sweep(out.join("sweep1.png"), &one)?;
    println!("wrote {}", out.display());
    Ok(())
}
