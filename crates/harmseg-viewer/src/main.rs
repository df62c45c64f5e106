//! `harmseg-viewer [MESH | SESSION.json] [--screenshot OUT.png] [--demo-cut]
//! [--stroke A,B [--repeat K] [--cold] [--accept]] [--session-out OUT.json]`
//!
//! Opens the viewer on MESH (OBJ, OFF, PLY, STL, glTF), a saved session, or, with no argument,
//! the generated teddy. The options are parsed by [`harmseg_viewer::main_with_args`] (the Python
//! wheel's `harmseg-viewer` command runs the same function); `--help` lists them.

use std::process::ExitCode;

fn main() -> ExitCode {
    let code = harmseg_viewer::main_with_args(std::env::args().skip(1).collect());
    ExitCode::from(code.clamp(0, 255) as u8)
}
