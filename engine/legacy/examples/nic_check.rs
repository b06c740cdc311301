//! Parses `.nic` files given on the command line and prints their diagnostics.

use std::path::Path;

fn main() {
    for arg in std::env::args().skip(1) {
        match raystage_legacy::parse_file(Path::new(&arg)) {
            Ok(scene) => {
                for w in &scene.warnings {
                    println!("{w}\n");
                }
                println!("{arg}: ok, {} items", scene.items.len());
            }
            Err(e) => println!("{e}\n{arg}: failed"),
        }
    }
}
