//! Times the front end (threshold, erosion, labelling, region statistics) on
//! a raw little-endian float32 height map, for `tests/bench/frontend_vs_opencv.py`.
//!
//! ```text
//! front_end_timing FILE WIDTH HEIGHT [REPEATS]
//! ```
//! Prints `regions N median_ms M`, then one line per region:
//! `region AREA MIN_X MIN_Y MAX_X MAX_Y`.

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 4 {
        eprintln!("usage: front_end_timing FILE WIDTH HEIGHT [REPEATS]");
        std::process::exit(2);
    }
    let bytes = std::fs::read(&args[1]).unwrap_or_else(|e| {
        eprintln!("{}: {e}", args[1]);
        std::process::exit(2)
    });
    let (w, h): (usize, usize) = (args[2].parse().unwrap_or(0), args[3].parse().unwrap_or(0));
    let repeats: usize = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(30);
    if bytes.len() != w * h * 4 {
        eprintln!("{} bytes is not {w} x {h} float32", bytes.len());
        std::process::exit(2);
    }
    let img: Vec<f32> = bytes
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect();
    let mut times = Vec::new();
    let mut regions = Vec::new();
    for _ in 0..repeats.max(1) {
        let t = std::time::Instant::now();
        regions = segmentation::front_end::front_end(&img, w, h, 0.005, 1).1;
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    println!(
        "regions {} median_ms {:.3}",
        regions.len(),
        times[times.len() / 2]
    );
    for r in &regions {
        println!(
            "region {} {} {} {} {}",
            r.area, r.min_x, r.min_y, r.max_x, r.max_y
        );
    }
}
