//! GUS throughput: one camera frame (587 x 272 mono8, a stripe over a box
//! profile with pixel noise) through detection, triangulation and binning;
//! and a whole subscan of 247 frames (164 mm at 4 cm/s, 60 Hz). Real time is
//! 16.7 ms per frame; the target is 100 times faster (0.167 ms).

use criterion::{Criterion, black_box, criterion_group, criterion_main};
use gus::{Assembler, SubscanGeometry};
use retrieval_geometry::scanner_head::ScannerHead;
use retrieval_geometry::{Iso3, SplitMix64};

#[allow(
    clippy::cast_possible_truncation,
    clippy::cast_sign_loss,
    clippy::cast_precision_loss
)]
fn frame(head: &ScannerHead, rng: &mut SplitMix64) -> Vec<u8> {
    let cam = head.camera();
    let (w, h) = (cam.width, cam.rows);
    let mut img: Vec<u8> = (0..w * h).map(|_| (rng.next_u64() % 8) as u8).collect();
    for c in 0..w {
        // A box 6 cm tall over the middle third of the stripe.
        let height = if (w / 3..2 * w / 3).contains(&c) {
            0.06
        } else {
            0.0
        };
        let x = (c as f64 + 0.5 - w as f64 / 2.0) * head.resolution_x();
        let Some((_, v)) = head.project(
            &cam,
            &retrieval_geometry::Vec3::new(x, 0.0, -head.standoff + height),
        ) else {
            continue;
        };
        for r in (v as usize).saturating_sub(4)..(v as usize + 5).min(h) {
            let d = r as f64 + 0.5 - v;
            img[r * w + c] = img[r * w + c].saturating_add((200.0 * (-d * d / 2.88).exp()) as u8);
        }
    }
    img
}

fn bench(c: &mut Criterion) {
    let head = ScannerHead::default();
    let mut rng = SplitMix64::new(1);
    let frames: Vec<Vec<u8>> = (0..16).map(|_| frame(&head, &mut rng)).collect();
    let geometry = SubscanGeometry {
        world_from_image: Iso3::translation(-head.width / 2.0, 0.0, 0.0),
        resolution_x: head.resolution_x(),
        resolution_y: 0.04 / 60.0,
        columns: 587,
        rows: 247,
    };
    let w = head.camera().width;
    let pose = |k: usize| {
        #[allow(clippy::cast_precision_loss)]
        let y = k as f64 * 0.04 / 60.0;
        Iso3::translation(0.0, y, head.standoff)
    };
    c.bench_function("gus_frame", |b| {
        let mut asm = Assembler::new(geometry.clone(), head.clone(), true, 40);
        let mut k = 0;
        b.iter(|| {
            k = (k + 1) % 247;
            asm.add_frame(black_box(&frames[k % 16]), w, &pose(k))
        });
    });
    c.bench_function("gus_subscan_247_frames", |b| {
        b.iter(|| {
            let mut asm = Assembler::new(geometry.clone(), head.clone(), true, 40);
            for k in 0..247 {
                let _ = asm.add_frame(black_box(&frames[k % 16]), w, &pose(k));
            }
            asm.frames_received
        });
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
