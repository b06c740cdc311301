//! `raystage-subdivide IN.obj OUT.obj [--levels N]`: splits every triangle into
//! four by its edge midpoints, `N` times (default 1). Midpoints are shared between
//! the two triangles of an edge, so a watertight mesh stays watertight.

use std::io::{BufWriter, Write};

use raystage_bvh::bench::{load_obj, subdivide_midpoint};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let (mut pos, mut levels) = (Vec::new(), 1u32);
    while let Some(a) = args.next() {
        if a == "--levels" {
            levels = args.next().ok_or("--levels N")?.parse()?;
        } else {
            pos.push(a);
        }
    }
    let [input, output] = pos.as_slice() else {
        return Err("usage: raystage-subdivide IN.obj OUT.obj [--levels N]".into());
    };
    let (mut v, mut f) = load_obj(input)?;
    for _ in 0..levels {
        f = subdivide_midpoint(&mut v, &f);
    }
    let mut w = BufWriter::with_capacity(1 << 20, std::fs::File::create(output)?);
    for p in &v {
        writeln!(w, "v {} {} {}", p.x, p.y, p.z)?;
    }
    for t in &f {
        writeln!(w, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1)?;
    }
    w.flush()?;
    println!("{}: {} vertices, {} triangles", output, v.len(), f.len());
    Ok(())
}
