//! The simulator's world kept on disk (`world_file`), so that a simulator
//! killed and started again finds the cell as it was left, as a restarted
//! hardware driver finds the real one: the objects where they lie (those
//! added by a fault included), the arms' joints, the hand's layout, opening
//! and grip, the object it holds, the laser, the sensor noise's state and the
//! truth log (what was removed, touched, moved), and the simulated clock
//! (the new simulator's time goes on from the old one's, never back).
//!
//! The file is written whole under a temporary name and renamed (a process
//! killed mid-write leaves the previous state), under the world's lock (one
//! instant of the world): at the end of every change a client learns of
//! (a hand command, a fault, a trajectory's end, the laser) before the
//! answer goes out, and during a trajectory at most every
//! [`MOTION_PERIOD`].

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use nalgebra::{Quaternion, Translation3, UnitQuaternion};
use retrieval_geometry::Iso3;
use retrieval_geometry::rng::SplitMix64;
use retrieval_geometry::superquadric::Superquadric;
use scene_sim::Params;
use scene_sim::hand_sim::Layout;
use scene_sim::scene::WorldObject;
use serde::{Deserialize, Serialize};

use crate::{Laser, TruthLog, World};

/// Saves during a motion at most this often (wall time): a simulator killed
/// mid-trajectory restarts with its arm where it was up to this long before.
pub const MOTION_PERIOD: Duration = Duration::from_millis(100);

/// The format's version; a file of another is refused.
const VERSION: u32 = 1;

/// A pose as `[x, y, z, qx, qy, qz, qw]`.
type PoseArray = [f64; 7];

fn to_array(i: &Iso3) -> PoseArray {
    let t = i.translation.vector;
    let q = i.rotation.coords;
    [t.x, t.y, t.z, q.x, q.y, q.z, q.w]
}

fn from_array(a: &PoseArray) -> Result<Iso3, String> {
    if !a.iter().all(|v| v.is_finite()) {
        return Err(format!("pose {a:?} is not finite"));
    }
    let q = Quaternion::new(a[6], a[3], a[4], a[5]);
    if q.norm() < 0.5 {
        return Err(format!("pose {a:?}: no rotation"));
    }
    Ok(Iso3::from_parts(
        Translation3::new(a[0], a[1], a[2]),
        UnitQuaternion::from_quaternion(q),
    ))
}

#[derive(Debug, Serialize, Deserialize)]
struct SavedObject {
    id: u32,
    name: String,
    pose: PoseArray,
    a: [f64; 3],
    e1: f64,
    e2: f64,
}

#[derive(Debug, Serialize, Deserialize)]
struct SavedHand {
    /// `GraspPlan.GRASP_*`.
    layout: u8,
    aperture: f64,
    grip: f64,
    /// The held object and its pose in the tool frame.
    held: Option<(u32, PoseArray)>,
    /// Physics: each finger's inner face from the axis, metres.
    finger_radii: Vec<f64>,
    /// Physics: the grip the fingers squeeze with (`None`: held open or at
    /// rest where they are).
    squeezing: Option<f64>,
}

/// What the file holds.
#[derive(Debug, Serialize, Deserialize)]
pub struct SavedWorld {
    version: u32,
    /// The scene and the noise's seed it was started with: a file of another
    /// run is refused.
    scene_file: String,
    seed: i64,
    physics: bool,
    objects: Vec<SavedObject>,
    next_id: u32,
    scanner_joints: [f64; 6],
    hand_joints: [f64; 6],
    hand: SavedHand,
    laser: Option<Laser>,
    tactile_noise: f64,
    rng: u64,
    log: TruthLog,
    /// The simulated clock: wall-clock ns since the epoch, the simulated
    /// time then (ns), and its pace (simulated seconds per wall second).
    clock: (i64, i64, f64),
}

/// Where the world is kept, and when it was last written.
#[derive(Debug)]
pub struct WorldFile {
    path: Option<PathBuf>,
    last: Mutex<Option<Instant>>,
    /// The simulated clock's epoch (wall ns, simulated ns, pace).
    clock: (i64, i64, f64),
}

/// The world kept in `world_file`, when the file exists: a simulator
/// started with it resumes it ([`resume`]), and goes on with its clock.
pub fn load(p: &Params) -> Result<Option<SavedWorld>, String> {
    let path = Path::new(&p.world_file);
    if p.world_file.is_empty() || !path.exists() {
        return Ok(None);
    }
    let what = path.display();
    let text = std::fs::read(path).map_err(|e| format!("world_file {what}: {e}"))?;
    let s: SavedWorld = serde_json::from_slice(&text)
        .map_err(|e| format!("world_file {what} is not a saved world: {e}"))?;
    if s.version != VERSION {
        return Err(format!(
            "world_file {what} is of version {}, this simulator reads {VERSION}",
            s.version
        ));
    }
    Ok(Some(s))
}

impl SavedWorld {
    /// The simulated clock's epoch it was saved with (wall ns, simulated
    /// ns, pace), when its pace is valid.
    pub fn clock(&self) -> Option<(i64, i64, f64)> {
        (self.clock.2.is_finite() && self.clock.2 > 0.0).then_some(self.clock)
    }
}

impl WorldFile {
    /// The file of `world_file` (none when empty); `clock`: the simulated
    /// clock's epoch, kept with the world.
    pub fn new(p: &Params, clock: (i64, i64, f64)) -> Self {
        Self {
            path: (!p.world_file.is_empty()).then(|| PathBuf::from(&p.world_file)),
            last: Mutex::new(None),
            clock,
        }
    }

    /// Writes the world now.
    pub fn save(&self, w: &World, p: &Params) -> Result<(), String> {
        let Some(path) = &self.path else {
            return Ok(());
        };
        let json = serde_json::to_vec(&saved(w, p, self.clock)).map_err(|e| e.to_string())?;
        let tmp = path.with_extension("tmp");
        std::fs::write(&tmp, json)
            .and_then(|()| std::fs::rename(&tmp, path))
            .map_err(|e| format!("{}: {e}", path.display()))?;
        if let Ok(mut last) = self.last.lock() {
            *last = Some(Instant::now());
        }
        Ok(())
    }

    /// Writes the world when the last write is [`MOTION_PERIOD`] old.
    pub fn save_in_motion(&self, w: &World, p: &Params) -> Result<(), String> {
        let due = self.path.is_some()
            && self
                .last
                .lock()
                .map_or(true, |l| l.is_none_or(|t| t.elapsed() >= MOTION_PERIOD));
        if due { self.save(w, p) } else { Ok(()) }
    }
}

fn saved(w: &World, p: &Params, clock: (i64, i64, f64)) -> SavedWorld {
    let ph = w.physics.as_ref();
    SavedWorld {
        version: VERSION,
        scene_file: p.scene_file.clone(),
        seed: p.seed,
        physics: ph.is_some(),
        objects: w
            .objects
            .iter()
            .map(|o| SavedObject {
                id: o.id,
                name: o.name.clone(),
                pose: to_array(&o.sq.world_from_object),
                a: o.sq.a,
                e1: o.sq.e1,
                e2: o.sq.e2,
            })
            .collect(),
        next_id: w.next_id,
        scanner_joints: w.scanner.joints,
        hand_joints: w.hand_arm.joints,
        hand: SavedHand {
            layout: w.hand.layout.code(),
            aperture: w.hand.aperture,
            grip: w.hand.grip,
            held: w.hand.held.map(|(id, pose)| (id, to_array(&pose))),
            finger_radii: ph
                .map(scene_sim::physics::Physics::finger_radii)
                .unwrap_or_default(),
            squeezing: ph
                .and_then(|ph| (ph.held().is_some() && ph.grip() > 0.0).then(|| ph.grip())),
        },
        laser: w.laser,
        tactile_noise: w.tactile_noise,
        rng: w.rng.state(),
        log: w.log.clone(),
        clock,
    }
}

/// Puts the saved world `s` (of `world_file`) into `w` (loaded from the
/// same scene and settled); a summary for the log.
pub fn resume(s: &SavedWorld, w: &mut World, p: &Params) -> Result<String, String> {
    let what = &p.world_file;
    if s.scene_file != p.scene_file || s.seed != p.seed || s.physics != w.physics.is_some() {
        return Err(format!(
            "world_file {what} holds scene {:?} (seed {}, physics {}), not this run's {:?} (seed {}, physics {}): remove it to start afresh",
            s.scene_file,
            s.seed,
            s.physics,
            p.scene_file,
            p.seed,
            w.physics.is_some()
        ));
    }
    let mut objects = Vec::new();
    for o in &s.objects {
        let ok =
            o.a.iter().all(|v| v.is_finite() && *v > 0.0) && o.e1.is_finite() && o.e2.is_finite();
        if !ok {
            return Err(format!(
                "world_file {what}: object {} has no valid shape",
                o.id
            ));
        }
        objects.push(WorldObject {
            id: o.id,
            name: o.name.clone(),
            sq: Superquadric {
                world_from_object: from_array(&o.pose)
                    .map_err(|e| format!("world_file {what}: object {}: {e}", o.id))?,
                a: o.a,
                e1: o.e1,
                e2: o.e2,
            },
        });
    }
    let held = match s.hand.held {
        Some((id, pose)) => Some((
            id,
            from_array(&pose).map_err(|e| format!("world_file {what}: held object: {e}"))?,
        )),
        None => None,
    };
    w.scanner.joints = s.scanner_joints;
    w.hand_arm.joints = s.hand_joints;
    let layout = Layout::from_code(s.hand.layout);
    if let Some(ph) = w.physics.as_mut() {
        // The bodies of the scene's objects stay (their materials are the
        // scene's); removed ones leave, added ones (a fault's, of the
        // default material) come in; then every one is put where it was.
        for (id, _) in ph.poses() {
            if !objects.iter().any(|o| o.id == id) {
                ph.remove_object(id);
            }
        }
        let present: Vec<u32> = ph.poses().iter().map(|(id, _)| *id).collect();
        for o in objects.iter().filter(|o| !present.contains(&o.id)) {
            ph.add_object(o, p.physics.default_material())
                .map_err(|e| format!("world_file {what}: {e}"))?;
        }
        for o in &objects {
            ph.place_object(o.id, &o.sq.world_from_object);
        }
        ph.attach_arm(&w.hand_arm.arm.link_poses(&w.hand_arm.joints));
        ph.teleport_hand(&w.hand_arm.tool_pose());
        ph.restore_hand(layout, &s.hand.finger_radii, s.hand.squeezing);
    }
    w.objects = objects;
    w.next_id = s
        .next_id
        .max(w.objects.iter().map(|o| o.id + 1).max().unwrap_or(1));
    w.hand.layout = layout;
    w.hand.aperture = s.hand.aperture;
    w.hand.grip = s.hand.grip;
    w.hand.held = held;
    w.laser = s.laser;
    w.tactile_noise = s.tactile_noise;
    w.rng = SplitMix64::new(s.rng);
    w.log = s.log.clone();
    let regripped = match (w.physics.as_ref(), held) {
        (Some(ph), Some((id, _))) if ph.held() != Some(id) => {
            w.hand.held = None;
            format!(", but object {id} it held slipped when the fingers closed again")
        }
        (_, Some((id, _))) => format!(", the hand holding object {id}"),
        _ => String::new(),
    };
    Ok(format!(
        "resumed the world of {what}: {} object(s) on the table, {} removed{regripped}",
        w.objects.len(),
        w.log.removed.len()
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(scene: &str, physics: bool, file: &Path) -> Params {
        let mut p = Params {
            scene_file: Path::new(env!("CARGO_MANIFEST_DIR"))
                .join(format!("../../config/scenes/{scene}.yaml"))
                .display()
                .to_string(),
            world_file: file.display().to_string(),
            ..Params::default()
        };
        p.physics.enabled = physics;
        p
    }

    fn temp(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("scene_sim-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("works");
        dir.join("world.json")
    }

    /// A world changed the ways a retrieval changes it.
    fn changed(p: &Params) -> World {
        let mut w = crate::load_world(p).expect("works");
        let gone = w.objects.remove(0).id;
        if let Some(ph) = w.physics.as_mut() {
            ph.remove_object(gone);
        }
        w.log.removed.push(gone);
        w.log.moved.push(crate::TruthMove {
            object: w.objects[0].id,
            during: "trajectory".into(),
            distance: 0.01,
            tilt: 0.0,
            at: 12.5,
        });
        w.objects[0].sq.world_from_object.translation.vector.x += 0.02;
        let pose = w.objects[0].sq.world_from_object;
        let id = w.objects[0].id;
        if let Some(ph) = w.physics.as_mut() {
            ph.place_object(id, &pose);
        }
        w.hand_arm.joints[0] += 0.1;
        w.scanner.joints[1] -= 0.05;
        w.tactile_noise = 0.2;
        w.rng.next_u64();
        w.next_id = 7;
        w.laser = Some(Laser {
            set_id: 3,
            subscan_index: 2,
            frames: 40,
        });
        w
    }

    fn same_world(a: &World, b: &World) {
        assert_eq!(a.objects.len(), b.objects.len());
        for (x, y) in a.objects.iter().zip(&b.objects) {
            assert_eq!(
                (x.id, &x.name, x.sq.a, x.sq.e1, x.sq.e2),
                (y.id, &y.name, y.sq.a, y.sq.e1, y.sq.e2)
            );
            let d = (x.sq.world_from_object.translation.vector
                - y.sq.world_from_object.translation.vector)
                .norm();
            assert!(d < 1e-3, "object {} {d} m from where it was", x.id);
        }
        assert_eq!(a.hand_arm.joints, b.hand_arm.joints);
        assert_eq!(a.scanner.joints, b.scanner.joints);
        assert_eq!(a.log.removed, b.log.removed);
        assert_eq!(a.log.moved.len(), b.log.moved.len());
        assert_eq!(a.rng.state(), b.rng.state());
        assert_eq!((a.next_id, a.tactile_noise), (b.next_id, b.tactile_noise));
        assert_eq!(
            a.laser.map(|l| (l.set_id, l.subscan_index, l.frames)),
            b.laser.map(|l| (l.set_id, l.subscan_index, l.frames))
        );
    }

    #[test]
    fn a_saved_world_resumes_as_it_was_left_with_and_without_physics() {
        for physics in [false, true] {
            let file = temp(&format!("resume-{physics}"));
            let p = params("three_separated", physics, &file);
            let before = changed(&p);
            let wf = WorldFile::new(&p, (5, 7, 8.0));
            wf.save(&before, &p).expect("works");
            let saved = load(&p).expect("read").expect("the file exists");
            assert_eq!(saved.clock(), Some((5, 7, 8.0)));
            let mut after = crate::load_world(&p).expect("works");
            let summary = resume(&saved, &mut after, &p).expect("works");
            assert!(
                summary.contains("2 object(s) on the table, 1 removed"),
                "{summary}"
            );
            same_world(&before, &after);
            if let Some(ph) = after.physics.as_ref() {
                // The bodies are the objects left, where they were left.
                let mut ids: Vec<u32> = ph.poses().iter().map(|(id, _)| *id).collect();
                ids.sort_unstable();
                assert_eq!(ids, after.objects.iter().map(|o| o.id).collect::<Vec<_>>());
                let moved = ph.poses()[0].1.translation.vector;
                let want = after
                    .objects
                    .iter()
                    .find(|o| o.id == ph.poses()[0].0)
                    .expect("works");
                assert!((moved - want.sq.world_from_object.translation.vector).norm() < 1e-3);
            }
        }
    }

    #[test]
    fn an_object_a_fault_added_comes_back_and_a_held_one_stays_in_the_hand() {
        let file = temp("added");
        let p = params("three_separated", false, &file);
        let mut w = crate::load_world(&p).expect("works");
        let mut added = w.objects[0].clone();
        added.id = w.next_id;
        added.name = format!("added_{}", added.id);
        added.sq.world_from_object.translation.vector.y += 0.1;
        w.next_id += 1;
        w.objects.push(added.clone());
        w.hand.held = Some((w.objects[1].id, Iso3::translation(0.0, 0.0, 0.05)));
        WorldFile::new(&p, (0, 0, 1.0)).save(&w, &p).expect("works");
        let mut r = crate::load_world(&p).expect("works");
        let saved = load(&p).expect("read").expect("the file exists");
        let summary = resume(&saved, &mut r, &p).expect("works");
        assert!(
            summary.contains(&format!("the hand holding object {}", w.objects[1].id)),
            "{summary}"
        );
        assert_eq!(r.hand.held.map(|h| h.0), Some(w.objects[1].id));
        assert!(
            r.objects
                .iter()
                .any(|o| o.id == added.id && o.name == added.name)
        );
        assert_eq!(r.next_id, w.next_id);
    }

    #[test]
    fn a_file_of_another_scene_or_no_world_is_refused_with_the_reason() {
        let file = temp("other");
        let p = params("three_separated", false, &file);
        WorldFile::new(&p, (0, 0, 1.0))
            .save(&crate::load_world(&p).expect("works"), &p)
            .expect("works");
        let other = params("demo", false, &file);
        let mut w = crate::load_world(&other).expect("works");
        let saved = load(&other).expect("read").expect("the file exists");
        let e = resume(&saved, &mut w, &other).expect_err("refused");
        assert!(
            e.contains("three_separated") && e.contains("remove it to start afresh"),
            "{e}"
        );
        std::fs::write(&file, b"{\"version\": 1, \"objects\": ").expect("works");
        let e = load(&other).expect_err("refused");
        assert!(e.contains("is not a saved world"), "{e}");
        // Nothing of it reached the world.
        assert_eq!(
            w.objects.len(),
            crate::load_world(&other).expect("works").objects.len()
        );
    }

    #[test]
    fn no_file_is_kept_when_none_is_named() {
        let p = Params::default();
        assert!(matches!(load(&p), Ok(None)));
    }
}
