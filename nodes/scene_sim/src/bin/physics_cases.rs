//! Prints the canonical physical cases (`scene_sim::canonical`) as JSON: a
//! list of `{name, expect, outcome, value, measure}`, for the cross-check
//! against MuJoCo (`tests/python/test_physics.py`).

use std::process::ExitCode;

fn main() -> ExitCode {
    match scene_sim::canonical::run_all() {
        Ok(cases) => match serde_json::to_string_pretty(&cases) {
            Ok(json) => {
                println!("{json}");
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("physics_cases: {e}");
                ExitCode::FAILURE
            }
        },
        Err(e) => {
            eprintln!("physics_cases: {e}");
            ExitCode::FAILURE
        }
    }
}
