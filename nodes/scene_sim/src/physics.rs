//! Rigid-body physics of the scene and the hand, with `rapier3d-f64`.
//!
//! - The table is a fixed box whose top is the support plane and whose
//!   footprint is the table's extent: an object pushed or released past its
//!   edge falls.
//! - Every object is a dynamic body: a convex hull of its superquadric's
//!   surface sampled in (eta, omega) (the renderer draws the exact
//!   superquadric at the body's pose), its mass from its density, its own
//!   friction and restitution.
//! - The hand: the palm and the wrist are one kinematic body that follows
//!   the hand arm's tool pose; each finger is a dynamic body on a prismatic
//!   joint to the palm along its closing direction, driven by a motor. Closing
//!   is a velocity motor whose force is capped at the grip force, so a finger
//!   stops where the object pushes back with that force, and what the object
//!   feels is that force; open and preshaped fingers are held by a stiff
//!   position motor.
//! - The tactile sensors read the engine's contact impulses on each finger:
//!   a contact whose normal points along the finger's inward direction
//!   (within 45 degrees) is on the inner face, any other (the outer face, the
//!   tip, the sides) is an outer contact.
//!
//! Units are SI; rapier's types (glam) are converted at this module's
//! boundary, the rest of the crate speaks nalgebra.

use rapier3d_f64::math::{Pose, Rotation, Vector};
use rapier3d_f64::prelude::{
    CoefficientCombineRule, ColliderBuilder, ColliderHandle, Group, ImpulseJointHandle,
    InteractionGroups, InteractionTestMode, JointAxis, MassProperties, MotorModel, PhysicsWorld,
    PrismaticJointBuilder, RigidBodyBuilder, RigidBodyHandle,
};
use retrieval_geometry::hand::HandModel;
use retrieval_geometry::superquadric::mass_properties;
use retrieval_geometry::{Iso3, Vec3};
use serde::{Deserialize, Serialize};

use crate::hand_sim::{Finger, Layout, Touch, fingers};
use crate::scene::{SceneFile, WorldObject};

/// Parameters of the physical world (`physics.*` of `config/scene_sim.yaml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PhysicsParams {
    /// Simulate rigid-body physics; false: the geometric hand of earlier
    /// versions (a grasp holds when every finger touches the object).
    pub enabled: bool,
    /// Physics time step, seconds.
    pub step: f64,
    /// Density of an object the scene gives none, kg/m^3.
    pub density: f64,
    /// Friction coefficient of an object the scene gives none.
    pub friction: f64,
    /// Restitution of an object the scene gives none.
    pub restitution: f64,
    /// Friction of the finger pads; a pad-object contact takes the smaller of the two.
    pub finger_friction: f64,
    /// Mass of one finger, kg.
    pub finger_mass: f64,
    /// Largest force of a finger held open or preshaped, newtons.
    pub finger_hold_force: f64,
    /// Speed of a closing finger, m/s.
    pub closing_speed: f64,
    /// Longest time the scene is given to come to rest after it is loaded or
    /// changed, seconds.
    pub settle_time: f64,
    /// Samples of a hull along each of the superquadric's two angles.
    pub hull_samples: u32,
    /// An object displaced further than this by a hand motion is logged as moved, metres.
    pub moved_threshold: f64,
    /// An object tilted further than this by a hand motion is logged as toppled, radians.
    pub topple_angle: f64,
    /// A contact between the robot (or the object it carries) and another
    /// object above this force is a true collision, newtons.
    pub collision_force: f64,
    /// Angular damping of the objects, 1/s: the rolling resistance the
    /// engine lacks (an ellipsoid or a lying cylinder would roll on forever).
    pub angular_damping: f64,
    /// Share of each contact's impulse of the last step the solver starts
    /// the next from (rapier's warm-start coefficient), in (0, 1]: below 1
    /// the impulses a statically indeterminate load once took fade, so the
    /// contact forces read what holds the bodies (see [`Physics::new`]).
    pub warmstart: f64,
}

impl Default for PhysicsParams {
    fn default() -> Self {
        Self {
            enabled: true,
            step: 0.004,
            density: 700.0,
            friction: 0.5,
            restitution: 0.05,
            finger_friction: 1.0,
            finger_mass: 0.05,
            finger_hold_force: 40.0,
            closing_speed: 0.05,
            settle_time: 2.0,
            hull_samples: 24,
            moved_threshold: 0.005,
            topple_angle: 0.5,
            collision_force: 0.3,
            angular_damping: 0.5,
            warmstart: 0.99,
        }
    }
}

impl PhysicsParams {
    /// The material of an object that gives none (an object a fault adds).
    pub fn default_material(&self) -> Material {
        Material {
            density: self.density,
            friction: self.friction,
            restitution: self.restitution,
        }
    }

    /// Checks the values.
    pub fn validate(&self) -> Result<(), String> {
        let positive = [
            ("physics.step", self.step),
            ("physics.density", self.density),
            ("physics.finger_mass", self.finger_mass),
            ("physics.finger_hold_force", self.finger_hold_force),
            ("physics.closing_speed", self.closing_speed),
            ("physics.moved_threshold", self.moved_threshold),
            ("physics.topple_angle", self.topple_angle),
            ("physics.collision_force", self.collision_force),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name} = {v} must be a positive number"));
            }
        }
        if self.step > 0.02 {
            return Err(format!(
                "physics.step = {} must be at most 0.02 s",
                self.step
            ));
        }
        for (name, v) in [
            ("physics.friction", self.friction),
            ("physics.finger_friction", self.finger_friction),
            ("physics.restitution", self.restitution),
            ("physics.settle_time", self.settle_time),
            ("physics.angular_damping", self.angular_damping),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{name} = {v} must be a number >= 0"));
            }
        }
        if self.restitution > 1.0 {
            return Err(format!(
                "physics.restitution = {} must lie in [0, 1]",
                self.restitution
            ));
        }
        if !(self.warmstart > 0.0 && self.warmstart <= 1.0) {
            return Err(format!(
                "physics.warmstart = {} must lie in (0, 1]",
                self.warmstart
            ));
        }
        if !(8..=96).contains(&self.hull_samples) {
            return Err(format!(
                "physics.hull_samples = {} must lie in [8, 96]",
                self.hull_samples
            ));
        }
        Ok(())
    }
}

/// An object's material.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// kg/m^3.
    pub density: f64,
    /// Coulomb friction coefficient.
    pub friction: f64,
    /// Restitution.
    pub restitution: f64,
}

const TABLE: Group = Group::GROUP_1;
const OBJECTS: Group = Group::GROUP_2;
const ROBOT: Group = Group::GROUP_3;

fn groups(member: Group, filter: Group) -> InteractionGroups {
    InteractionGroups::new(member, filter, InteractionTestMode::And)
}

fn to_vector(v: &Vec3) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// nalgebra isometry to rapier pose.
pub fn to_pose(iso: &Iso3) -> Pose {
    let q = iso.rotation.quaternion();
    Pose::from_parts(
        to_vector(&iso.translation.vector),
        Rotation::from_xyzw(q.i, q.j, q.k, q.w).normalize(),
    )
}

/// rapier pose to nalgebra isometry.
pub fn from_pose(p: &Pose) -> Iso3 {
    let r = p.rotation;
    Iso3::from_parts(
        nalgebra::Translation3::new(p.translation.x, p.translation.y, p.translation.z),
        nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(r.w, r.x, r.y, r.z)),
    )
}

#[derive(Debug, Clone, Copy)]
struct Body {
    id: u32,
    body: RigidBodyHandle,
    collider: ColliderHandle,
}

#[derive(Debug, Clone, Copy)]
struct FingerBody {
    finger: Finger,
    body: RigidBodyHandle,
    collider: ColliderHandle,
    joint: ImpulseJointHandle,
}

/// What the robot touched during an [`Physics::advance`] and how the hand
/// feels at its end.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Contacts {
    /// The tactile readings at the end (0 = the table among the objects).
    pub touch: Touch,
    /// Peak contact force between any robot part (finger, palm, wrist) and
    /// each object it touched, newtons; the table is object 0.
    pub robot: Vec<(u32, f64)>,
    /// Peak contact force between the arm's links and each object they touched, newtons.
    pub arm: Vec<(u32, f64)>,
    /// Peak contact force between the carried object and each other object it touched, newtons.
    pub carried: Vec<(u32, f64)>,
    /// The held object, if it left the hand during the motion.
    pub lost: Option<u32>,
}

/// The normal impulse the solver applied through a manifold's contacts, N s.
fn manifold_impulse(m: &rapier3d_f64::geometry::ContactManifold) -> f64 {
    m.points.iter().map(|p| p.data.impulse).sum()
}

impl Contacts {
    /// The peak force of the robot on object `id` (0 if it never touched it), newtons.
    pub fn peak_on(&self, id: u32) -> f64 {
        self.robot
            .iter()
            .filter(|(i, _)| *i == id)
            .map(|(_, f)| *f)
            .fold(0.0, f64::max)
    }
}

fn raise(list: &mut Vec<(u32, f64)>, id: u32, f: f64) {
    match list.iter_mut().find(|(i, _)| *i == id) {
        Some(e) => e.1 = e.1.max(f),
        None => list.push((id, f)),
    }
}

/// Radii of the capsules that stand for the hand arm's upper arm, its
/// shoulder-to-elbow offset and its forearm, metres (the PUMA 560's links
/// are castings about 14, 12 and 9 cm across).
pub const ARM_LINK_RADII: [f64; 3] = [0.07, 0.06, 0.045];

/// One of the arm's links: a kinematic capsule riding a link frame.
#[derive(Debug, Clone)]
struct ArmLink {
    body: RigidBodyHandle,
    collider: ColliderHandle,
    /// Where the next step's motion ends (the link frame's pose).
    target: Iso3,
}

/// The physical world.
pub struct Physics {
    world: PhysicsWorld,
    params: PhysicsParams,
    hand: HandModel,
    table: ColliderHandle,
    objects: Vec<Body>,
    palm: RigidBodyHandle,
    palm_colliders: Vec<ColliderHandle>,
    fingers: Vec<FingerBody>,
    arm: Vec<ArmLink>,
    layout: Layout,
    tool: Iso3,
    held: Option<u32>,
    grip: f64,
}

impl std::fmt::Debug for Physics {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Physics")
            .field("objects", &self.objects.len())
            .field("layout", &self.layout)
            .field("held", &self.held)
            .finish_non_exhaustive()
    }
}

/// Surface samples of a superquadric in its own frame, uniform in its two
/// angles (the poles included).
pub fn hull_points(o: &WorldObject, samples: u32) -> Vec<Vector> {
    let n = samples.max(4);
    let mut out = Vec::new();
    for i in 0..=n {
        let eta = -std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * f64::from(i) / f64::from(n);
        for j in 0..(2 * n) {
            let omega = -std::f64::consts::PI + std::f64::consts::PI * f64::from(j) / f64::from(n);
            let p = retrieval_geometry::superquadric::surface_point_local(
                o.sq.a, o.sq.e1, o.sq.e2, eta, omega,
            );
            out.push(to_vector(&p));
        }
    }
    out
}

/// The collision shape of an object: a primitive when the superquadric is,
/// to the scanner's resolution, one: a box (both squarenesses at most 0.2:
/// the edges' rounding is under 4 % of the semi-axis), an upright circular
/// cylinder, a sphere, or for squarenesses in (0.2, 0.6] a box with rounded
/// edges whose rounding meets the superquadric on the diagonal; else the
/// convex hull of its surface (the rounder shapes, which rest on a vertex or
/// a small facet). A flat face of a hull has many vertices, and parry's
/// contact manifolds take at most four of them, so a hull resting on such a
/// face rocks and walks (measured: 9 mm in 10 s for a box of squareness
/// 0.1); primitives rest still.
fn object_shape(o: &WorldObject, samples: u32) -> Result<ColliderBuilder, String> {
    let [a1, a2, a3] = o.sq.a;
    let (e1, e2) = (o.sq.e1, o.sq.e2);
    {
        if e1 <= 0.2 && e2 <= 0.2 {
            return Ok(ColliderBuilder::cuboid(a1, a2, a3));
        }
        if e1 <= 0.2 && (0.95..=1.05).contains(&e2) && (a1 - a2).abs() <= 1e-4 {
            // parry's cylinder stands along its y axis; the object's is z.
            return Ok(
                ColliderBuilder::cylinder(a3, a1.max(a2)).rotation(Vector::new(
                    std::f64::consts::FRAC_PI_2,
                    0.0,
                    0.0,
                )),
            );
        }
        if (0.95..=1.05).contains(&e1)
            && (0.95..=1.05).contains(&e2)
            && (a1 - a2).abs() <= 1e-4
            && (a2 - a3).abs() <= 1e-4
        {
            return Ok(ColliderBuilder::ball(a1));
        }
        let e = e1.max(e2);
        if e1 > 0.2 && e2 > 0.2 && e <= 0.6 {
            // On the diagonal the superquadric reaches 2^(-e/2) of the box's
            // corner; a rounded box of border b reaches 1 - b (1 - 1/sqrt 2).
            let b = (1.0 - 2f64.powf(-e / 2.0)) / (1.0 - std::f64::consts::FRAC_1_SQRT_2)
                * a1.min(a2).min(a3);
            return Ok(ColliderBuilder::round_cuboid(a1 - b, a2 - b, a3 - b, b));
        }
    }
    ColliderBuilder::convex_hull(&hull_points(o, samples))
        .ok_or_else(|| format!("object {}: no convex hull of its surface", o.id))
}

impl Physics {
    /// The world of a scene file's `objects` (as [`SceneFile::objects`]
    /// gives them), each with its material from the file.
    pub fn for_scene(
        scene: &SceneFile,
        objects: &[WorldObject],
        extent: [f64; 4],
        hand: HandModel,
        tool: &Iso3,
        params: PhysicsParams,
    ) -> Result<Self, String> {
        let with: Vec<(WorldObject, Material)> = objects
            .iter()
            .cloned()
            .zip(scene.materials(&params))
            .collect();
        Self::new(&with, scene.support_plane_z, extent, hand, tool, params)
    }

    /// The world of `objects` on a table at `plane_z` spanning `extent`
    /// `[x_min, x_max, y_min, y_max]`, the hand open at `tool`.
    pub fn new(
        objects: &[(WorldObject, Material)],
        plane_z: f64,
        extent: [f64; 4],
        hand: HandModel,
        tool: &Iso3,
        params: PhysicsParams,
    ) -> Result<Self, String> {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -9.81);
        world.integration_parameters.dt = params.step;
        // Objects are centimetres across: tolerances scale with this.
        world.integration_parameters.length_unit = 0.01;
        world.integration_parameters.num_solver_iterations = 8;
        // Full warm-starting (rapier's default, 1) keeps the impulses that
        // earlier steps found wherever a load is statically indeterminate,
        // and the contact forces then read that memory, not the load: a box
        // of 0.82 N, placed 0.1 mm into a neighbour, presses it at the table
        // friction's limit (0.33 N) for ever; pinched across, it reads 3.86
        // N on the table and 0.61 N on the neighbour, and the truth counts
        // that as the carried box's collision the instant the lift begins.
        // Starting each substep from `warmstart` (0.99) of them lets that
        // memory fade: the pair settles apart (0.00 N), and after the pinch
        // the neighbour reads 0.13 N and the table 1.75 N
        // (`cargo run --release -p scene_sim --example close_press`). Less
        // fades it further (0.95: 0.01 and 0.83 N) but lets grips slip, as
        // static friction is rebuilt each step: of about 74 grips lifted,
        // turned and carried, 2 are lost at 1, 3 at 0.99, 8 at 0.95
        // (`cargo run --release -p scene_sim --example grip_slip`).
        world.integration_parameters.warmstart_coefficient = params.warmstart;
        // rapier's default contacts (30 Hz) are soft enough for a 5 N finger
        // of 50 g to sink centimetres into what it squeezes; stiffen them.
        world.integration_parameters.contact_softness =
            rapier3d_f64::dynamics::SpringCoefficients::new(200.0, 5.0);
        world.integration_parameters.static_contact_softness =
            rapier3d_f64::dynamics::SpringCoefficients::new(400.0, 5.0);
        let half = [
            (extent[1] - extent[0]) / 2.0,
            (extent[3] - extent[2]) / 2.0,
            0.05,
        ];
        let table_body = world.insert_body(RigidBodyBuilder::fixed().translation(Vector::new(
            (extent[0] + extent[1]) / 2.0,
            (extent[2] + extent[3]) / 2.0,
            plane_z - half[2],
        )));
        let table = world.insert_collider(
            ColliderBuilder::cuboid(half[0], half[1], half[2])
                .friction(params.friction)
                .collision_groups(groups(TABLE, OBJECTS | ROBOT)),
            Some(table_body),
        );
        let palm =
            world.insert_body(RigidBodyBuilder::kinematic_position_based().pose(to_pose(tool)));
        let mut palm_colliders = Vec::new();
        let to_z = Rotation::from_rotation_x(std::f64::consts::FRAC_PI_2);
        let palm_half = 0.01;
        palm_colliders.push(
            world.insert_collider(
                ColliderBuilder::cylinder(palm_half, hand.palm_radius)
                    .position(Pose::from_parts(
                        Vector::new(0.0, 0.0, hand.palm_to_wrist - palm_half),
                        to_z,
                    ))
                    .collision_groups(groups(ROBOT, OBJECTS | TABLE)),
                Some(palm),
            ),
        );
        let wrist_half = ((hand.palm_to_wrist - 2.0 * palm_half) / 2.0).max(0.005);
        palm_colliders.push(
            world.insert_collider(
                ColliderBuilder::cylinder(wrist_half, 0.035)
                    .position(Pose::from_parts(Vector::new(0.0, 0.0, wrist_half), to_z))
                    .collision_groups(groups(ROBOT, OBJECTS | TABLE)),
                Some(palm),
            ),
        );
        let mut physics = Self {
            world,
            params,
            hand,
            table,
            objects: Vec::new(),
            palm,
            palm_colliders,
            fingers: Vec::new(),
            arm: Vec::new(),
            layout: Layout::Cylindrical,
            tool: *tool,
            held: None,
            grip: 0.0,
        };
        for (o, m) in objects {
            physics.add_object(o, *m)?;
        }
        let open = physics.hand.max_aperture;
        physics.set_layout(Layout::Cylindrical, open);
        Ok(physics)
    }

    /// Adds an object as a dynamic body.
    pub fn add_object(&mut self, o: &WorldObject, m: Material) -> Result<(), String> {
        let hull = object_shape(o, self.params.hull_samples)?;
        // The body's mass and inertia are the superquadric's own, exactly,
        // not the collision shape's: a hull of a few hundred points is
        // smaller than the surface it samples, and parry gives a rounded
        // box the mass of its inner box (dimforge/parry#138: the block of
        // isolated seed 0 weighed 12 g instead of 53 g, and fingers of 50 g
        // sank through it while closing).
        let (mass, inertia) = mass_properties(o.sq.a, o.sq.e1, o.sq.e2, m.density);
        let body = self.world.insert_body(
            RigidBodyBuilder::dynamic()
                .pose(to_pose(&o.sq.world_from_object))
                .angular_damping(self.params.angular_damping)
                .additional_mass_properties(MassProperties::new(
                    Vector::ZERO,
                    mass,
                    Vector::new(inertia[0], inertia[1], inertia[2]),
                ))
                .ccd_enabled(true)
                .user_data(u128::from(o.id)),
        );
        let collider = self.world.insert_collider(
            hull.density(0.0)
                .friction(m.friction)
                .restitution(m.restitution)
                .collision_groups(groups(OBJECTS, TABLE | OBJECTS | ROBOT))
                .user_data(u128::from(o.id)),
            Some(body),
        );
        self.objects.push(Body {
            id: o.id,
            body,
            collider,
        });
        Ok(())
    }

    /// Removes an object (taken out of the scene).
    pub fn remove_object(&mut self, id: u32) {
        if let Some(i) = self.objects.iter().position(|b| b.id == id) {
            let b = self.objects.remove(i);
            self.world.remove_body(b.body);
        }
        if self.held == Some(id) {
            self.held = None;
        }
    }

    /// Puts an object at a pose, at rest.
    pub fn place_object(&mut self, id: u32, pose: &Iso3) {
        if let Some(b) = self.objects.iter().find(|b| b.id == id)
            && let Some(body) = self.world.bodies.get_mut(b.body)
        {
            body.set_position(to_pose(pose), true);
            body.set_linvel(Vector::ZERO, true);
            body.set_angvel(Vector::ZERO, true);
        }
    }

    /// Every object's pose.
    pub fn poses(&self) -> Vec<(u32, Iso3)> {
        self.objects
            .iter()
            .filter_map(|b| {
                self.world
                    .bodies
                    .get(b.body)
                    .map(|body| (b.id, from_pose(body.position())))
            })
            .collect()
    }

    /// The object's mass, kg.
    pub fn mass(&self, id: u32) -> Option<f64> {
        let b = self.objects.iter().find(|b| b.id == id)?;
        self.world.bodies.get(b.body).map(|b| b.mass())
    }

    /// The normal force of each contact of object `id` with the table (0)
    /// or another object, newtons.
    pub fn contact_forces(&self, id: u32) -> Vec<(u32, f64)> {
        self.objects
            .iter()
            .find(|b| b.id == id)
            .map(|b| self.pair_forces(b.collider))
            .unwrap_or_default()
    }

    /// The held object.
    pub fn held(&self) -> Option<u32> {
        self.held
    }

    /// True when every object is asleep (at rest).
    pub fn at_rest(&self) -> bool {
        self.objects.iter().all(|b| {
            self.world
                .bodies
                .get(b.body)
                .is_none_or(|body| body.is_sleeping() || body.linvel().length() < 1e-4)
        })
    }

    fn finger_rotation(f: &Finger) -> nalgebra::UnitQuaternion<f64> {
        let out = Vec3::new(f.out.x, f.out.y, 0.0);
        let perp = Vec3::new(-f.out.y, f.out.x, 0.0);
        nalgebra::UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_basis_unchecked(
            &[out, perp, Vec3::z()],
        ))
    }

    /// The finger's joint anchor on the palm (the tool frame) and its closing axis (outward).
    fn anchor(&self, f: &Finger) -> (Vec3, Vec3) {
        let perp = Vec3::new(-f.out.y, f.out.x, 0.0);
        (
            perp * f.lateral
                + Vec3::z() * (self.hand.palm_to_wrist + self.hand.finger_length / 2.0),
            Vec3::new(f.out.x, f.out.y, 0.0),
        )
    }

    /// The finger body's pose in the tool frame with its inner face `r` from the axis.
    fn finger_local(&self, f: &Finger, r: f64) -> Iso3 {
        let (anchor, axis) = self.anchor(f);
        Iso3::from_parts(
            nalgebra::Translation3::from(anchor + axis * (r + self.hand.finger_thickness / 2.0)),
            nalgebra::UnitQuaternion::identity(),
        )
    }

    /// Rebuilds the fingers in `layout`, their inner faces `aperture / 2` from the axis.
    pub fn set_layout(&mut self, layout: Layout, aperture: f64) {
        for f in std::mem::take(&mut self.fingers) {
            self.world.remove_body(f.body);
        }
        self.layout = layout;
        self.held = None;
        let r = aperture / 2.0;
        let t = self.hand.finger_thickness;
        let max_r = self.hand.max_aperture / 2.0;
        for finger in fingers(layout, &self.hand) {
            let pose = self.tool * self.finger_local(&finger, r);
            let body = self.world.insert_body(
                RigidBodyBuilder::dynamic()
                    .pose(to_pose(&pose))
                    .can_sleep(false)
                    .ccd_enabled(true),
            );
            let rot = Self::finger_rotation(&finger);
            let collider = self.world.insert_collider(
                ColliderBuilder::cuboid(
                    t / 2.0,
                    self.hand.finger_width / 2.0,
                    self.hand.finger_length / 2.0,
                )
                .position(to_pose(&Iso3::from_parts(
                    nalgebra::Translation3::identity(),
                    rot,
                )))
                .mass(self.params.finger_mass)
                .friction(self.params.finger_friction)
                .friction_combine_rule(CoefficientCombineRule::Min)
                .collision_groups(groups(ROBOT, OBJECTS | TABLE)),
                Some(body),
            );
            let (anchor, axis) = self.anchor(&finger);
            let joint = PrismaticJointBuilder::new(to_vector(&axis))
                .local_anchor1(to_vector(&anchor))
                .local_anchor2(Vector::ZERO)
                .limits([t / 2.0, max_r + t / 2.0])
                .motor_model(MotorModel::ForceBased)
                .motor_position(r + t / 2.0, 4000.0, 100.0)
                .motor_max_force(self.params.finger_hold_force)
                .contacts_enabled(false);
            let joint = self.world.insert_impulse_joint(self.palm, body, joint);
            self.fingers.push(FingerBody {
                finger,
                body,
                collider,
                joint,
            });
        }
    }

    /// The grip force of the last close, newtons per finger (0 once opened).
    pub fn grip(&self) -> f64 {
        self.grip
    }

    /// Puts the hand back as it was (a simulator restarted from its saved
    /// world): the fingers in `layout` with their inner faces at `radii`
    /// from the axis, held there; with `grip`, squeezing again with that
    /// force (the object between them is held again when it is gripped).
    /// The palm is where [`Self::teleport_hand`] put it.
    pub fn restore_hand(&mut self, layout: Layout, radii: &[f64], grip: Option<f64>) {
        let r0 = radii
            .first()
            .copied()
            .unwrap_or(self.hand.max_aperture / 2.0);
        self.set_layout(layout, 2.0 * r0);
        let t = self.hand.finger_thickness;
        let tool = self.tool;
        let local: Vec<(Iso3, f64)> = self
            .fingers
            .iter()
            .zip(radii)
            .map(|(f, r)| (self.finger_local(&f.finger, *r), *r))
            .collect();
        for (f, (l, r)) in self.fingers.iter().zip(local) {
            if let Some(b) = self.world.bodies.get_mut(f.body) {
                b.set_position(to_pose(&(tool * l)), true);
            }
            if let Some(j) = self.world.impulse_joints.get_mut(f.joint, true) {
                j.data
                    .set_motor(JointAxis::LinX, r + t / 2.0, 0.0, 4000.0, 100.0)
                    .set_motor_max_force(JointAxis::LinX, self.params.finger_hold_force);
            }
        }
        if let Some(g) = grip {
            self.close(g);
        }
    }

    /// Each finger's inner face distance from the axis, metres.
    pub fn finger_radii(&self) -> Vec<f64> {
        self.fingers
            .iter()
            .map(|f| {
                let (anchor, axis) = self.anchor(&f.finger);
                let p = self
                    .world
                    .bodies
                    .get(f.body)
                    .map(|b| from_pose(b.position()).translation.vector)
                    .unwrap_or_default();
                let local = self.tool.inverse_transform_point(&p.into()).coords;
                (local - anchor).dot(&axis) - self.hand.finger_thickness / 2.0
            })
            .collect()
    }

    /// The opening between the thumb's inner face and the opposing fingers'
    /// (for three fingers at 120 degrees, twice their mean distance from the axis).
    pub fn aperture(&self) -> f64 {
        let r = self.finger_radii();
        match self.layout {
            Layout::Spherical => 2.0 * r.iter().sum::<f64>() / r.len().max(1) as f64,
            _ => {
                let others = &r[1.min(r.len())..];
                r.first().copied().unwrap_or(0.0)
                    + others.iter().sum::<f64>() / others.len().max(1) as f64
            }
        }
    }

    /// How many times a finger's force the thumb pushes with: the thumb
    /// stands against the others and pushes with their sum, so the object
    /// stays where it is (the spherical layout is balanced at 120 degrees).
    #[allow(clippy::cast_precision_loss)]
    fn thumb_factor(&self) -> f64 {
        match self.layout {
            Layout::Spherical => 1.0,
            _ => (self.fingers.len().max(2) - 1) as f64,
        }
    }

    fn drive_fingers(&mut self, close: Option<f64>, radius: f64) {
        let t = self.hand.finger_thickness;
        let opposing = self.thumb_factor();
        for (k, f) in self.fingers.iter().enumerate() {
            if let Some(j) = self.world.impulse_joints.get_mut(f.joint, true) {
                match close {
                    Some(force) => {
                        let force = if k == 0 { force * opposing } else { force };
                        j.data
                            .set_motor_velocity(JointAxis::LinX, -self.params.closing_speed, 1000.0)
                            .set_motor_max_force(JointAxis::LinX, force);
                    }
                    None => {
                        j.data
                            .set_motor(JointAxis::LinX, radius + t / 2.0, 0.0, 4000.0, 100.0)
                            .set_motor_max_force(JointAxis::LinX, self.params.finger_hold_force);
                    }
                }
            }
        }
    }

    /// One physics step with the palm moving to `palm`; folds the contacts into `acc`.
    fn step(&mut self, palm: &Iso3, acc: &mut Contacts) {
        if let Some(b) = self.world.bodies.get_mut(self.palm) {
            b.set_next_kinematic_position(to_pose(palm));
        }
        for l in &self.arm {
            if let Some(b) = self.world.bodies.get_mut(l.body) {
                b.set_next_kinematic_position(to_pose(&l.target));
            }
        }
        self.world.step();
        for l in &self.arm {
            for (id, f) in self.pair_forces(l.collider) {
                raise(&mut acc.arm, id, f);
            }
        }
        self.tool = *palm;
        let carried = self.held;
        let robot: Vec<ColliderHandle> = self
            .palm_colliders
            .iter()
            .copied()
            .chain(self.fingers.iter().map(|f| f.collider))
            .collect();
        for c in robot {
            for (id, f) in self.pair_forces(c) {
                if Some(id) != carried {
                    raise(&mut acc.robot, id, f);
                }
            }
        }
        if let Some(hb) = carried.and_then(|h| self.objects.iter().find(|b| b.id == h)) {
            for (id, f) in self.pair_forces(hb.collider) {
                if id != 0 {
                    raise(&mut acc.carried, id, f);
                }
            }
        }
    }

    /// The object a collider belongs to; 0 for the table, `None` for the robot.
    fn body_id(&self, c: ColliderHandle) -> Option<u32> {
        if c == self.table {
            return Some(0);
        }
        self.objects.iter().find(|b| b.collider == c).map(|b| b.id)
    }

    /// The normal force of every contact pair of collider `c` with the table
    /// or an object, newtons (pairs pressing with none left out).
    fn pair_forces(&self, c: ColliderHandle) -> Vec<(u32, f64)> {
        let dt = self.params.step;
        self.world
            .narrow_phase
            .contact_pairs_with(c)
            .filter_map(|pair| {
                let other = if pair.collider1 == c {
                    pair.collider2
                } else {
                    pair.collider1
                };
                let id = self.body_id(other)?;
                let f = pair
                    .solver_manifolds()
                    .iter()
                    .map(manifold_impulse)
                    .sum::<f64>()
                    / dt;
                (f > 0.0).then_some((id, f))
            })
            .collect()
    }

    /// The tactile readings now.
    pub fn touch(&self) -> Touch {
        let dt = self.params.step;
        let mut t = Touch::default();
        for f in &self.fingers {
            let inward = self
                .world
                .bodies
                .get(self.palm)
                .map(|p| p.position().rotation * Vector::new(-f.finger.out.x, -f.finger.out.y, 0.0))
                .unwrap_or(Vector::ZERO);
            let (mut outer, mut inner) = (0.0f64, 0.0f64);
            let mut inner_best: Option<(f64, u32)> = None;
            for pair in self.world.narrow_phase.contact_pairs_with(f.collider) {
                let (other, sign) = if pair.collider1 == f.collider {
                    (pair.collider2, 1.0)
                } else {
                    (pair.collider1, -1.0)
                };
                let Some(id) = self.body_id(other) else {
                    continue;
                };
                for m in pair.solver_manifolds() {
                    let force = manifold_impulse(m) / dt;
                    if force <= 1e-6 {
                        continue;
                    }
                    // The normal from the finger towards the other body.
                    let n = m.data.normal * sign;
                    if n.dot(inward) > 0.7 {
                        inner += force;
                        if inner_best.is_none_or(|(b, _)| force > b) {
                            inner_best = Some((force, id));
                        }
                    } else {
                        outer += force;
                        if !t.outer_objects.contains(&id) {
                            t.outer_objects.push(id);
                        }
                    }
                }
            }
            t.outer.push(outer);
            t.inner.push(inner);
            t.inner_objects.push(inner_best.map(|(_, id)| id));
        }
        t
    }

    /// The object held between the thumb and an opposing finger, each pressing
    /// it with at least half the grip force.
    fn gripped(&self, t: &Touch) -> Option<u32> {
        let min = 0.5 * self.grip;
        let thumb = t.inner_objects.first().copied().flatten()?;
        if thumb == 0 || t.inner.first().copied().unwrap_or(0.0) < min {
            return None;
        }
        let opposed = t
            .inner_objects
            .iter()
            .zip(&t.inner)
            .skip(1)
            .any(|(o, f)| *o == Some(thumb) && *f >= min);
        opposed.then_some(thumb)
    }

    /// Moves the palm from where it is to `target` over `duration` seconds
    /// (rotation slerped), stepping the world; returns what was touched.
    pub fn advance(&mut self, target: &Iso3, duration: f64) -> Contacts {
        let mut acc = Contacts::default();
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let n = ((duration / self.params.step).ceil() as usize).max(1);
        let start = self.tool;
        let arm_from: Vec<Iso3> = self.arm_poses();
        let arm_to: Vec<Iso3> = self.arm.iter().map(|l| l.target).collect();
        let mut lost_for = 0.0;
        for k in 1..=n {
            #[allow(clippy::cast_precision_loss)]
            let s = k as f64 / n as f64;
            let palm = start.lerp_slerp(target, s);
            for ((l, a), b) in self.arm.iter_mut().zip(&arm_from).zip(&arm_to) {
                l.target = a.lerp_slerp(b, s);
            }
            self.step(&palm, &mut acc);
            if let Some(h) = self.held {
                let t = self.touch();
                let touching = t
                    .inner_objects
                    .iter()
                    .zip(&t.inner)
                    .filter(|(o, f)| **o == Some(h) && **f > 0.05)
                    .count();
                if touching >= 2 {
                    lost_for = 0.0;
                } else {
                    lost_for += self.params.step;
                    if lost_for >= 0.1 {
                        acc.lost = Some(h);
                        self.held = None;
                    }
                }
            }
        }
        acc.touch = self.touch();
        acc
    }

    /// Lets the world run with the palm still for up to `max_time` seconds,
    /// until every object is at rest; returns the time it took.
    pub fn settle(&mut self, max_time: f64) -> f64 {
        let mut t = 0.0;
        let tool = self.tool;
        let mut acc = Contacts::default();
        while t < max_time {
            self.step(&tool, &mut acc);
            t += self.params.step;
            if t > 0.1 && self.at_rest() {
                break;
            }
        }
        t
    }

    /// Closes the fingers with `grip` newtons each until they stop (on an
    /// object or shut), at most 2 s; the object gripped between the thumb
    /// and an opposing finger is then held.
    pub fn close(&mut self, grip: f64) -> Contacts {
        self.grip = grip;
        self.held = None;
        self.drive_fingers(Some(grip), 0.0);
        let tool = self.tool;
        let mut acc = Contacts::default();
        let mut last = self.finger_radii();
        let mut still = 0.0;
        let mut t = 0.0;
        while t < 2.0 {
            self.step(&tool, &mut acc);
            t += self.params.step;
            let r = self.finger_radii();
            let moved = r
                .iter()
                .zip(&last)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            last = r;
            if moved < 1e-6 {
                still += self.params.step;
            } else {
                still = 0.0;
            }
            if still >= 0.05 {
                break;
            }
        }
        acc.touch = self.touch();
        self.held = self.gripped(&acc.touch);
        self.hold_fingers(grip);
        acc
    }

    /// Once closed, each finger squeezes with the force it closed with, as
    /// a spring `HOLD_SQUEEZE` past where it stopped: a finger pushed out
    /// pushes back harder and one let in pushes less, so what the fingers
    /// hold stays where they closed on it. Still closing at full force
    /// (the motors driving inwards, each at its limit), the fingers' forces
    /// balance at any position and a gripped object drifts across the
    /// grip as the hand moves: by 0 to 2.2 mm over a 50 mm lift, with the
    /// hand's turn (a box gripped across 46.8 mm).
    fn hold_fingers(&mut self, grip: f64) {
        const HOLD_SQUEEZE: f64 = 0.001;
        let t = self.hand.finger_thickness;
        let opposing = self.thumb_factor();
        let mass = self.params.finger_mass;
        let radii = self.finger_radii();
        for (k, (f, r)) in self.fingers.iter().zip(radii).enumerate() {
            let force = if k == 0 { grip * opposing } else { grip };
            let stiffness = force / HOLD_SQUEEZE;
            if let Some(j) = self.world.impulse_joints.get_mut(f.joint, true) {
                j.data
                    .set_motor(
                        JointAxis::LinX,
                        r + t / 2.0 - HOLD_SQUEEZE,
                        0.0,
                        stiffness,
                        2.0 * (stiffness * mass).sqrt(),
                    )
                    .set_motor_max_force(JointAxis::LinX, 3.0 * force);
            }
        }
    }

    /// Opens the fingers to `aperture` (releasing what they hold) and lets
    /// the world settle, at most `settle_time`.
    pub fn open(&mut self, aperture: f64) -> Contacts {
        self.held = None;
        self.grip = 0.0;
        self.drive_fingers(None, aperture / 2.0);
        let tool = self.tool;
        let mut acc = Contacts::default();
        let mut t = 0.0;
        while t < 0.3 {
            self.step(&tool, &mut acc);
            t += self.params.step;
        }
        let rest = self.params.settle_time;
        let mut s = 0.0;
        while s < rest {
            self.step(&tool, &mut acc);
            s += self.params.step;
            if self.at_rest() {
                break;
            }
        }
        acc.touch = self.touch();
        acc
    }

    /// Gives the hand arm its links: a kinematic capsule from each of
    /// `frames[0..=3]`'s origins (the PUMA's link frames 1 to 4: shoulder,
    /// elbow, the forearm's root, the wrist centre) to the next, riding the
    /// later frame (in which the segment is fixed whatever the joint angles).
    /// What they press is [`Contacts::arm`]; they do not touch the table.
    pub fn attach_arm(&mut self, frames: &[Iso3]) {
        for l in std::mem::take(&mut self.arm) {
            self.world.remove_body(l.body);
        }
        for (k, pair) in frames.windows(2).take(ARM_LINK_RADII.len()).enumerate() {
            let (from, to) = (pair[0], pair[1]);
            let start = to
                .inverse_transform_point(&from.translation.vector.into())
                .coords;
            if start.norm() < 1e-6 {
                continue;
            }
            let body = self
                .world
                .insert_body(RigidBodyBuilder::kinematic_position_based().pose(to_pose(&to)));
            let collider = self.world.insert_collider(
                ColliderBuilder::capsule_from_endpoints(
                    to_vector(&start),
                    Vector::ZERO,
                    ARM_LINK_RADII[k],
                )
                .collision_groups(groups(ROBOT, OBJECTS)),
                Some(body),
            );
            self.arm.push(ArmLink {
                body,
                collider,
                target: to,
            });
        }
    }

    /// Where the arm's links go during the next motion: its link frames
    /// there, as for [`Self::attach_arm`] (the links move linearly to them).
    pub fn move_arm(&mut self, frames: &[Iso3]) {
        for (l, f) in self.arm.iter_mut().zip(frames.iter().skip(1)) {
            l.target = *f;
        }
    }

    fn arm_poses(&self) -> Vec<Iso3> {
        self.arm
            .iter()
            .map(|l| {
                self.world
                    .bodies
                    .get(l.body)
                    .map_or(l.target, |b| from_pose(b.position()))
            })
            .collect()
    }

    /// The palm's pose.
    pub fn tool(&self) -> Iso3 {
        self.tool
    }

    /// Moves the palm to `tool` at once (the hand far from everything).
    pub fn teleport_hand(&mut self, tool: &Iso3) {
        for l in &self.arm {
            if let Some(b) = self.world.bodies.get_mut(l.body) {
                b.set_position(to_pose(&l.target), true);
            }
        }
        let radii = self.finger_radii();
        self.tool = *tool;
        if let Some(b) = self.world.bodies.get_mut(self.palm) {
            b.set_position(to_pose(tool), true);
        }
        let local: Vec<Iso3> = self
            .fingers
            .iter()
            .zip(&radii)
            .map(|(f, r)| self.finger_local(&f.finger, *r))
            .collect();
        for (f, l) in self.fingers.iter().zip(local) {
            if let Some(b) = self.world.bodies.get_mut(f.body) {
                b.set_position(to_pose(&(tool * l)), true);
                b.set_linvel(Vector::ZERO, true);
                b.set_angvel(Vector::ZERO, true);
            }
        }
    }
}

/// Durations of the steps of a path under a trapezoidal speed profile: top
/// speed `v`, acceleration `a`, from rest to rest; `lengths` are the steps'
/// lengths (any unit, the same as `v` and `a`).
pub fn trapezoid_durations(lengths: &[f64], v: f64, a: f64) -> Vec<f64> {
    let total: f64 = lengths.iter().sum();
    if total <= 0.0 || !(v > 0.0 && a > 0.0) {
        return lengths
            .iter()
            .map(|l| if v > 0.0 { l / v } else { 0.0 })
            .collect();
    }
    // Peak speed: v, or lower when the path is too short to reach it.
    let vp = v.min((a * total).sqrt());
    let d_acc = vp * vp / (2.0 * a);
    let t_of = |s: f64| -> f64 {
        if s <= d_acc {
            (2.0 * s / a).sqrt()
        } else if s <= total - d_acc {
            vp / a + (s - d_acc) / vp
        } else {
            let cruise = (total - 2.0 * d_acc).max(0.0) / vp;
            let rem = (total - s).max(0.0);
            2.0 * vp / a + cruise - (2.0 * rem / a).sqrt()
        }
    };
    let mut s = 0.0;
    let mut prev = 0.0;
    lengths
        .iter()
        .map(|l| {
            s += l;
            let t = t_of(s.min(total));
            let d = (t - prev).max(0.0);
            prev = t;
            d
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::canonical::{far, world, world_of};
    use retrieval_geometry::puma560::tool_down;

    #[test]
    fn trapezoid_starts_and_ends_slowly_and_keeps_the_top_speed() {
        let d = trapezoid_durations(&[0.01; 100], 0.1, 1.0);
        let total: f64 = d.iter().sum();
        // 1 m at 0.1 m/s with 0.1 s ramps: 10 s + 0.1 s.
        assert!((total - 10.1).abs() < 1e-6, "{total}");
        assert!(d[0] > 0.1 && d[99] > 0.1);
        assert!((d[50] - 0.1).abs() < 1e-9);
        // Too short to reach the top speed: a triangle.
        let short = trapezoid_durations(&[0.001; 4], 1.0, 1.0);
        assert!((short.iter().sum::<f64>() - 2.0 * (0.004f64).sqrt()).abs() < 1e-9);
    }

    #[test]
    fn every_shipped_scene_comes_to_rest_where_it_was_placed() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/scenes");
        for entry in std::fs::read_dir(&dir).expect("scenes dir") {
            let path = entry.expect("entry").path();
            if path.extension().is_none_or(|e| e != "yaml") {
                continue;
            }
            let scene = SceneFile::load(&path).expect("scene");
            let objects = scene.objects().expect("objects");
            let mut p = world_of(&scene, &far()).expect("world");
            let _ = p.settle(2.0);
            for (o, (_, pose)) in objects.iter().zip(p.poses()) {
                let d =
                    (pose.translation.vector - o.sq.world_from_object.translation.vector).norm();
                assert!(
                    d < 1e-3,
                    "{}: {} moved {:.2} mm settling",
                    path.display(),
                    o.name,
                    d * 1e3
                );
            }
        }
    }

    /// Every shape's body weighs what its superquadric does, whatever the
    /// collision shape (parry gives a rounded box its inner box's mass).
    #[test]
    fn every_body_has_its_superquadrics_mass() {
        let scene = SceneFile::parse(
            "objects:\n  - {name: a, shape: rounded_block, x: -0.1, y: 0.0, size: [0.0279, 0.0183, 0.0186]}\n  - {name: b, shape: box, x: 0.0, y: 0.1, size: [0.02, 0.03, 0.04]}\n  - {name: c, shape: cylinder, x: 0.1, y: 0.0, size: [0.03, 0.03, 0.05]}\n  - {name: d, shape: ellipsoid, x: 0.0, y: -0.1, size: [0.03, 0.02, 0.025]}\n",
            "masses",
        )
        .expect("scene");
        let objects = scene.objects().expect("objects");
        let mut p = world_of(&scene, &far()).expect("world");
        // rapier folds the mass properties in at the first step.
        let _ = p.settle(0.01);
        for o in &objects {
            let want = mass_properties(o.sq.a, o.sq.e1, o.sq.e2, 700.0).0;
            let got = p.mass(o.id).expect("body");
            assert!(
                (got - want).abs() < 1e-9,
                "{}: {got} kg, want {want}",
                o.name
            );
        }
    }

    /// Isolated seed 0: a cylindrical grasp across a rounded block (5.6 x 3.7
    /// x 3.7 cm, squareness 0.4), the two coupled fingers near its ends.
    /// With the inner box's mass (12 g of 53) the fingers sank through it
    /// and it was squeezed 26 mm out of the hand.
    #[test]
    fn a_cylindrical_grasp_holds_a_rounded_block_at_its_width() {
        let block = "objects:\n  - {name: b, shape: rounded_block, size: [0.0279, 0.0183, 0.0186], x: -0.0344, y: 0.0416, yaw: -1.8803}\n";
        for yaw in [-1.8803, -1.8803 + std::f64::consts::PI] {
            let mut p = world(block, &far()).expect("world");
            let c = Vec3::new(-0.0344, 0.0416, 0.0);
            p.teleport_hand(&tool_down(c + Vec3::new(0.0, 0.0, 0.30), yaw));
            p.set_layout(Layout::Cylindrical, 0.0366 + 0.02);
            let _ = p.advance(&tool_down(c + Vec3::new(0.0, 0.0, 0.2), yaw), 1.0);
            let before = p.poses()[0].1.translation.vector;
            let _ = p.close(5.0);
            let moved = (p.poses()[0].1.translation.vector - before).norm();
            assert_eq!(p.held(), Some(1), "yaw {yaw}: not held");
            for r in p.finger_radii() {
                assert!((r - 0.0183).abs() < 1e-3, "yaw {yaw}: a finger at {r} m");
            }
            assert!(moved < 1e-3, "yaw {yaw}: squeezed {moved} m");
        }
    }

    /// What the planner's bearing rule (`coupled_fingers_bear`,
    /// `MAX_BEARING_TILT_DEG`) stands on. A cylindrical grip, lifted 20 cm
    /// and turned 178.5 degrees about the vertical at the wrist's 1 rad/s
    /// and 4 rad/s^2 (the turn to the carrying posture of packed seed 8409):
    /// a 50 mm can (its flank 24 degrees off where the coupled fingers' inner
    /// edges meet it), a 40 mm can (30 degrees) and a lying ellipsoid across
    /// its narrow side stay held with nothing on the outer sensors; a 34 mm
    /// can (36 degrees) slides in the wedge between the coupled fingers until
    /// one reads the can on its outer sensor (3.5 N or more), where a pinch holds it; a 26
    /// mm can (50 degrees) is not even gripped (the thumb pushes it between
    /// them), nor the ellipsoid across its long side (its narrow end slips
    /// between them), which a pinch holds.
    #[test]
    fn the_coupled_fingers_hold_what_they_bear_on_and_lose_what_slips_between_them() {
        // (held after the close, held after the turn, the largest outer reading).
        let grip = |scene: &str, layout: Layout, aperture: f64, yaw: f64| {
            let mut p = world(scene, &far()).expect("world");
            p.teleport_hand(&tool_down(Vec3::new(0.0, 0.0, 0.30), yaw));
            p.set_layout(layout, aperture);
            let _ = p.advance(&tool_down(Vec3::new(0.0, 0.0, 0.2), yaw), 1.0);
            let _ = p.close(5.0);
            let gripped = p.held().is_some();
            let mut outer = 0.0f64;
            for k in 1..=20 {
                let c = p.advance(
                    &tool_down(Vec3::new(0.0, 0.0, 0.2 + 0.01 * f64::from(k)), yaw),
                    0.05,
                );
                outer = c.touch.outer.iter().copied().fold(outer, f64::max);
            }
            let turn = 178.5f64.to_radians();
            let d = trapezoid_durations(&[turn / 50.0; 50], 1.0, 4.0);
            for (k, dt) in (1u32..).zip(&d) {
                let c = p.advance(
                    &tool_down(Vec3::new(0.0, 0.0, 0.4), yaw + turn * f64::from(k) / 50.0),
                    *dt,
                );
                outer = c.touch.outer.iter().copied().fold(outer, f64::max);
            }
            (gripped, p.held().is_some(), outer)
        };
        let can = |r: f64| {
            format!(
                "objects:\n  - {{name: c, shape: cylinder, size: [{r}, {r}, 0.04], x: 0.0, y: 0.0}}\n"
            )
        };
        let ellipsoid = "objects:\n  - {name: e, shape: ellipsoid, size: [0.0161, 0.03, 0.0162], x: 0.0, y: 0.0}\n";
        let quarter_turn = std::f64::consts::FRAC_PI_2;
        let holds = |(gripped, held, outer): (bool, bool, f64)| gripped && held && outer < 0.5;
        for yaw in [0.0, 0.4, 1.0, 2.0] {
            let g = grip(&can(0.025), Layout::Cylindrical, 0.07, yaw);
            assert!(holds(g), "50 mm can, yaw {yaw}: {g:?}");
            let (gripped, _, outer) = grip(&can(0.017), Layout::Cylindrical, 0.06, yaw);
            assert!(
                gripped && outer > 2.0,
                "34 mm can, yaw {yaw}: gripped {gripped}, outer {outer} N"
            );
            let g = grip(&can(0.017), Layout::Pinch, 0.06, yaw);
            assert!(holds(g), "34 mm can, pinch, yaw {yaw}: {g:?}");
            assert!(
                !grip(&can(0.013), Layout::Cylindrical, 0.06, yaw).0,
                "26 mm can, yaw {yaw}"
            );
        }
        // A 40 mm can (30 degrees) holds through every turn: the fingers
        // hold where they closed (`hold_fingers`).
        for yaw in [0.0, 0.4, 1.0, 2.0] {
            let g = grip(&can(0.020), Layout::Cylindrical, 0.06, yaw);
            assert!(holds(g), "40 mm can, yaw {yaw}: {g:?}");
        }
        // The tool y (the closing direction) along the world x at yaw pi/2:
        // across the ellipsoid's 32 mm; at yaw 0 along its 60 mm.
        assert!(holds(grip(
            ellipsoid,
            Layout::Cylindrical,
            0.06,
            quarter_turn
        )));
        assert!(!grip(ellipsoid, Layout::Cylindrical, 0.09, 0.0).0);
        assert!(holds(grip(ellipsoid, Layout::Pinch, 0.08, 0.0)));
    }

    /// The physics under the planner's spherical rule
    /// (`MAX_SPHERICAL_REACH_SPREAD`): three fingers closing together from
    /// one opening leave a can where it stood, shove an ellipse by about two
    /// thirds of how far apart they meet it, and shove a box met on two
    /// corners by up to 4 mm (then hold it within 1 mm of where it went); two fingers
    /// across the box leave it where it stood.
    #[test]
    fn three_fingers_closing_together_keep_a_can_still_and_shove_what_they_meet_apart() {
        // (shift by the close, shift in the hand over a 60 mm lift), mm.
        let grip = |shape: &str, a: f64, b: f64, layout: Layout, yaw: f64| {
            let scene = format!(
                "objects:\n  - {{name: o, shape: {shape}, size: [{a}, {b}, 0.03], x: 0.0, y: 0.0}}\n"
            );
            let mut p = world(&scene, &far()).expect("world");
            let start = p.poses()[0].1.translation.vector;
            p.teleport_hand(&tool_down(Vec3::new(0.0, 0.0, 0.28), yaw));
            p.set_layout(layout, 0.075);
            let _ = p.advance(&tool_down(Vec3::new(0.0, 0.0, 0.2), yaw), 1.0);
            let _ = p.close(5.0);
            let closed = p.poses()[0].1.translation.vector - start;
            for k in 1..=24 {
                let _ = p.advance(
                    &tool_down(Vec3::new(0.0, 0.0, 0.2 + 0.0025 * f64::from(k)), yaw),
                    0.05,
                );
            }
            assert!(p.held().is_some(), "{shape} {a} x {b}: held");
            let lifted = p.poses()[0].1.translation.vector - start;
            (closed.xy().norm() * 1e3, lifted.xy().norm() * 1e3)
        };
        let quarter = std::f64::consts::FRAC_PI_2;
        for yaw in [0.0, quarter] {
            let (c, l) = grip("cylinder", 0.025, 0.025, Layout::Spherical, yaw);
            assert!(c < 0.2 && l < 0.2, "can, yaw {yaw}: {c}, {l} mm");
            // 25 x 20 mm: they meet it 3.9 to 4.5 mm apart.
            let (c, l) = grip("ellipsoid", 0.025, 0.020, Layout::Spherical, yaw);
            assert!(
                (2.0..3.5).contains(&c) && (l - c).abs() < 0.3,
                "ellipse, yaw {yaw}: {c}, {l} mm"
            );
            // 25 x 23 mm: 1.5 mm apart, about 1 mm.
            let (c, _) = grip("ellipsoid", 0.025, 0.023, Layout::Spherical, yaw);
            assert!((0.6..1.4).contains(&c), "near round, yaw {yaw}: {c} mm");
        }
        // A 54 x 48 mm box, one finger on its short end and two on the
        // corners across (yaw pi/2) or turned from that: shoved by the close,
        // then held.
        let mut most = 0.0f64;
        for yaw in [quarter, 0.0, 0.3, 1.0] {
            let (c, l) = grip("box", 0.027, 0.024, Layout::Spherical, yaw);
            assert!(
                c < 5.0 && (l - c).abs() < 1.0,
                "box, spherical, yaw {yaw}: {c}, {l} mm"
            );
            most = most.max(c);
        }
        assert!(most > 2.0, "shoved by {most} mm at most");
        // Two fingers across its narrow side hold it within a millimetre.
        for layout in [Layout::Pinch, Layout::Cylindrical] {
            let (c, l) = grip("box", 0.027, 0.024, layout, 0.0);
            assert!(c < 0.5 && l < 1.0, "box, {layout:?}: {c}, {l} mm");
        }
    }

    /// What `hold_fingers` is for: a box gripped across 46.8 mm in a
    /// cylindrical grip, at any turn of the hand, stays where the fingers
    /// closed on it as the hand rises 50 mm, and each finger squeezes with
    /// the force it closed with (the thumb with the coupled fingers' sum).
    #[test]
    fn a_gripped_box_stays_where_the_fingers_closed_on_it_as_the_hand_rises() {
        for a in [0.0165, 0.025] {
            for yaw in [0.0f64, 0.5, 1.0, 1.5, 2.0, -1.974, 3.0] {
                let scene = format!(
                    "objects:\n  - {{name: o, shape: box, size: [{a}, 0.0234, 0.027], x: 0.0, y: 0.0, yaw: {yaw}}}\n"
                );
                let mut p = world(&scene, &far()).expect("world");
                p.teleport_hand(&tool_down(Vec3::new(0.0, 0.0, 0.30), yaw));
                p.set_layout(Layout::Cylindrical, 0.0643);
                let _ = p.advance(&tool_down(Vec3::new(0.0, 0.0, 0.2), yaw), 1.0);
                let _ = p.close(5.0);
                assert_eq!(p.held(), Some(1));
                let before = p.finger_radii();
                let mut inner = Vec::new();
                for k in 1..=100 {
                    let at = Vec3::new(0.0, 0.0, 0.2 + 0.0005 * f64::from(k));
                    inner = p.advance(&tool_down(at, yaw), 0.01).touch.inner;
                }
                assert_eq!(p.held(), Some(1));
                for (b, r) in before.iter().zip(p.finger_radii()) {
                    assert!((r - b).abs() < 1e-4, "{a}, yaw {yaw}: {b} -> {r} m");
                }
                for (k, f) in inner.iter().enumerate() {
                    let want = if k == 0 { 10.0 } else { 5.0 };
                    assert!((f - want).abs() < 0.2, "{a}, yaw {yaw}: finger {k} {f} N");
                }
            }
        }
    }

    /// What `physics.warmstart` is for: a box placed 0.1 mm into its
    /// neighbour, face to face, pinched across and lifted at 1 m/s^2. With
    /// the solver's memory fading, the pair settles apart and neither the
    /// close nor the lift's first instant presses the neighbour as hard as a
    /// true collision (`collision_force`); fully warm-started, the pair
    /// presses at the table friction's limit before the close and harder
    /// after it, and the truth would count the carried box's collision.
    #[test]
    fn a_box_pinched_beside_the_neighbour_it_touches_does_not_press_it() {
        let press = |warmstart: f64| {
            let params = PhysicsParams {
                warmstart,
                ..PhysicsParams::default()
            };
            let r = crate::canonical::close_press(params, 0.0).expect("close_press");
            (r.neighbour[0], r.neighbour[1], r.lifted)
        };
        let limit = PhysicsParams::default().collision_force;
        let (before, after, lifted) = press(PhysicsParams::default().warmstart);
        assert!(before < 0.05, "before the close: {before} N");
        assert!(
            after < limit && lifted < limit,
            "after {after} N, lifted {lifted} N"
        );
        let (before, after, lifted) = press(1.0);
        assert!(
            before > limit && after > before && lifted > limit,
            "fully warm-started: {before}, {after}, {lifted} N"
        );
    }

    /// The physics under the planner's draw-away (`draw_away`): a box
    /// pressed against a neighbour, as a push left the pair on packed seed
    /// 8509 (the poses after it), pinched and lifted straight up drags along
    /// the neighbour's side; drawn 2 mm away within the first 3 mm of the
    /// rise, it barely touches it.
    #[test]
    fn a_box_drawn_away_from_the_neighbour_it_touches_as_it_rises_does_not_drag_along_it() {
        let scene = "objects:\n  - {name: o01, shape: box, size: [0.0225, 0.023, 0.0435], x: -0.027496, y: -0.106315, yaw: -0.627305}\n  - {name: o02, shape: rounded_block, size: [0.0229, 0.0298, 0.0363], x: 0.006062, y: -0.065429, yaw: -0.627308}\n";
        let (x, y, yaw) = (-0.0275, -0.1063, 53.7f64.to_radians());
        // The largest force between the carried box and the other.
        let lift = |away: Vec3| {
            let mut p = world(scene, &far()).expect("world");
            p.teleport_hand(&tool_down(Vec3::new(x, y, 0.28), yaw));
            p.set_layout(Layout::Pinch, 0.063);
            let _ = p.advance(&tool_down(Vec3::new(x, y, 0.2), yaw), 1.0);
            let _ = p.close(5.0);
            assert_eq!(p.held(), Some(1));
            let mut peak = 0.0f64;
            for k in 1..=100 {
                let h = 0.0005 * f64::from(k);
                let at = Vec3::new(x, y, 0.2 + h) + away * (h / 0.003).min(1.0);
                let c = p.advance(&tool_down(at, yaw), 0.01);
                peak = c.carried.iter().map(|(_, f)| *f).fold(peak, f64::max);
            }
            assert_eq!(p.held(), Some(1));
            peak
        };
        // The pair touches along o01's minor axis (+y of its frame).
        let (s, c) = (-0.627305f64).sin_cos();
        let from_o02 = Vec3::new(s, -c, 0.0);
        let straight = lift(Vec3::zeros());
        assert!(straight > 0.3, "straight up: {straight} N");
        let drawn = lift(from_o02 * 0.002);
        assert!(drawn < 0.1, "drawn away: {drawn} N");
    }

    /// The physics under the planner's raised grasp (`raised_grasp_depth`):
    /// a tall can (36 mm across, 87 mm tall, as packed scenes place them)
    /// gripped by only its top 20 mm, the fingertips above its shorter
    /// neighbours, by a pinch and by a cylindrical grasp, stays held and
    /// upright through a 20 cm lift and a 40 cm carry at 0.2 m/s with 1
    /// m/s^2 ramps. (This world holds it so by as little as its top 2 mm:
    /// the planner's 20 mm are for a real hand's pads.)
    #[test]
    fn a_tall_can_gripped_by_its_top_20_mm_is_lifted_and_carried_upright() {
        for layout in [Layout::Pinch, Layout::Cylindrical] {
            let scene = "objects:\n  - {name: can, shape: cylinder, x: 0.0, y: 0.0, size: [0.018, 0.018, 0.0435]}\n";
            let mut p = world(scene, &far()).expect("world");
            // Fingertips 20 mm below the top: the palm 90 mm above them,
            // the wrist 100 mm above the palm.
            let wrist = 0.087 - 0.02 + 0.09 + 0.10;
            p.teleport_hand(&tool_down(Vec3::new(0.0, 0.0, wrist + 0.1), 0.0));
            p.set_layout(layout, 0.056);
            let _ = p.advance(&tool_down(Vec3::new(0.0, 0.0, wrist), 0.0), 1.0);
            let _ = p.close(5.0);
            assert_eq!(p.held(), Some(1), "{layout:?}: held");
            let lift = tool_down(Vec3::new(0.0, 0.0, wrist + 0.2), 0.0);
            let carry = tool_down(Vec3::new(0.4, 0.0, wrist + 0.2), 0.0);
            let held = crate::canonical::lift_and_carry(&mut p, &[(lift, 0.2), (carry, 0.4)]);
            let can = p.poses()[0].1;
            let tilt = (can.rotation * Vec3::z()).angle(&Vec3::z());
            assert!(held && p.held() == Some(1), "{layout:?}: dropped");
            assert!(tilt < 0.1, "{layout:?}: tilted {tilt} rad");
            assert!(
                (can.translation.x - 0.4).abs() < 0.01 && can.translation.z > 0.2,
                "{layout:?}: the can at {:?}",
                can.translation
            );
        }
    }

    /// A link of the arm swept through a box: the contact is the arm's
    /// (not the hand's), and the box is pushed.
    #[test]
    fn an_arm_link_sweeping_through_a_box_presses_it() {
        let mut p = world(
            "objects:\n  - {name: b, shape: box, x: 0.0, y: 0.0, size: [0.03, 0.03, 0.04]}\n",
            &far(),
        )
        .expect("world");
        let start = p.poses()[0].1.translation.vector;
        let link = |y: f64| {
            [
                Iso3::translation(-0.2, y, 0.05),
                Iso3::translation(0.2, y, 0.05),
            ]
        };
        p.attach_arm(&link(0.25));
        let tool = p.tool();
        let still = p.advance(&tool, 0.5);
        assert!(still.arm.is_empty(), "{:?}", still.arm);
        p.move_arm(&link(0.0));
        let c = p.advance(&tool, 1.0);
        assert!(c.robot.is_empty(), "the hand touched {:?}", c.robot);
        assert!(
            c.arm.iter().any(|(id, f)| *id == 1 && *f > 0.3),
            "{:?}",
            c.arm
        );
        let moved = p.poses()[0].1.translation.vector - start;
        assert!(moved.y < -0.05, "the box moved {moved:?}");
    }
}
