//! Prints the RON of a Mitsuba 3 scene: `cargo run -p raystage-mitsuba --example mitsuba2ron
//! scene.xml [NAME=VALUE ...]`.

fn main() {
    let mut args = std::env::args().skip(1);
    let Some(path) = args.next() else {
        eprintln!("usage: mitsuba2ron scene.xml [NAME=VALUE ...]");
        std::process::exit(2);
    };
    let defines = args.map(|a| raystage_mitsuba::parse_define(&a));
    let options = raystage_mitsuba::Options {
        defines: match defines.collect() {
            Ok(d) => d,
            Err(e) => {
                eprintln!("{e}");
                std::process::exit(1);
            }
        },
        out_dir: None,
    };
    match raystage_mitsuba::convert_file(path.as_ref(), &options) {
        Ok(ron) => print!("{ron}"),
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    }
}
