//! `harmseg-viewer [MESH | SESSION.json] [--screenshot OUT.png] [--demo-cut] [--stroke A,B [--repeat K] [--cold]]`
//!
//! Opens the viewer on MESH (OBJ, OFF, PLY, STL), a saved session, or, with no argument, the
//! generated teddy. `--screenshot OUT.png` saves a PNG of the window once the mesh is shown and
//! quits; `--demo-cut` first cuts the sample's head off with a stroke from head to body.
//! `--stroke A,B` is the latency run: it prints, per stroke, the viewer's own time from the
//! stroke's release to the frame that shows its proposal, and the frame rate while it worked.

use harmseg_viewer::StartOptions;
use std::path::PathBuf;
use std::process::ExitCode;

const USAGE: &str = "usage: harmseg-viewer [MESH | SESSION.json] [--screenshot OUT.png] [--demo-cut]
                      [--stroke A,B [--repeat K] [--cold]]

  --screenshot OUT.png  save a PNG of the window once the mesh is shown, then quit
  --demo-cut            first cut the sample's head off (with --screenshot)
  --stroke A,B          latency run: draw a stroke along the shortest path from vertex A to
                        vertex B once the mesh is shown and prepared, print the latency from its
                        release to the shown proposal and the frame rate while the worker ran,
                        then quit (or take the screenshot)
  --repeat K            draw that stroke K times (the later ones are later strokes on the part)
  --cold                draw the first stroke as soon as the mesh is shown, while it is prepared";

fn main() -> ExitCode {
    let mut start = StartOptions::default();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "-h" | "--help" => {
                println!("{USAGE}");
                return ExitCode::SUCCESS;
            }
            "--screenshot" => match args.next() {
                Some(p) => start.screenshot = Some(PathBuf::from(p)),
                None => {
                    eprintln!("--screenshot needs a path\n{USAGE}");
                    return ExitCode::FAILURE;
                }
            },
            "--demo-cut" => start.demo_cut = true,
            "--cold" => start.cold = true,
            "--stroke" => {
                let ab = args.next().and_then(|s| {
                    let (a, b) = s.split_once(',')?;
                    Some((a.trim().parse().ok()?, b.trim().parse().ok()?))
                });
                match ab {
                    Some(ab) => start.stroke = Some(ab),
                    None => {
                        eprintln!("--stroke needs two vertex ids A,B\n{USAGE}");
                        return ExitCode::FAILURE;
                    }
                }
            }
            "--repeat" => match args.next().and_then(|s| s.parse().ok()) {
                Some(k) => start.repeat = k,
                None => {
                    eprintln!("--repeat needs a count\n{USAGE}");
                    return ExitCode::FAILURE;
                }
            },
            s if s.starts_with("--") => {
                eprintln!("unknown option {s}\n{USAGE}");
                return ExitCode::FAILURE;
            }
            _ if start.path.is_none() => start.path = Some(PathBuf::from(a)),
            _ => {
                eprintln!("only one mesh can be given\n{USAGE}");
                return ExitCode::FAILURE;
            }
        }
    }
    match harmseg_viewer::run(start) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("harmseg-viewer: {e}");
            ExitCode::FAILURE
        }
    }
}
