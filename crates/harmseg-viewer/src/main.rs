//! `harmseg-viewer [MESH | SESSION.json] [--screenshot OUT.png] [--demo-cut]`
//!
//! Opens the viewer on MESH (OBJ, OFF, PLY, STL), a saved session, or, with no argument, the
//! generated teddy. `--screenshot OUT.png` saves a PNG of the window once the mesh is shown and
//! quits; `--demo-cut` first cuts the sample's head off with a stroke from head to body.

use harmseg_viewer::StartOptions;
use std::path::PathBuf;
use std::process::ExitCode;

const USAGE: &str = "usage: harmseg-viewer [MESH | SESSION.json] [--screenshot OUT.png] [--demo-cut]";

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
