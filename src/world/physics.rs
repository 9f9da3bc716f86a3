//! The rapier2d side of the world: one kinematic body with a cuboid collider per vehicle, contact
//! events for collisions and parry distance queries for body-to-body gaps.

use std::sync::Mutex;

use rapier2d::prelude::*;

/// Collects the collider pairs that start touching during a step.
#[derive(Default)]
struct ContactLog {
    started: Mutex<Vec<(ColliderHandle, ColliderHandle)>>,
}

impl EventHandler for ContactLog {
    fn handle_collision_event(
        &self,
        _: &RigidBodySet,
        _: &ColliderSet,
        event: CollisionEvent,
        _: Option<&ContactPair>,
    ) {
        if let CollisionEvent::Started(a, b, _) = event {
            self.started.lock().expect("contact log").push((a, b));
        }
    }

    fn handle_contact_force_event(
        &self,
        _: Real,
        _: &RigidBodySet,
        _: &ColliderSet,
        _: &ContactPair,
        _: Real,
    ) {
    }

    fn handle_soft_body_tear_event(&self, _: &SoftBodySet, _: &SoftBodyTearEvent) {}
}

/// The physics of the world's vehicles.
pub struct Physics {
    world: PhysicsWorld,
    log: ContactLog,
}

impl Physics {
    /// An empty world stepping `dt` seconds at a time.
    pub fn new(dt: f32) -> Self {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::ZERO;
        world.integration_parameters.dt = dt;
        Self {
            world,
            log: ContactLog::default(),
        }
    }

    /// Adds a vehicle body `length × width` (m) at `(x, y, yaw)`. With `report_contacts` its collider
    /// raises contact events against every other body.
    pub fn add_vehicle(
        &mut self,
        x: f32,
        y: f32,
        yaw: f32,
        length: f32,
        width: f32,
        report_contacts: bool,
    ) -> (RigidBodyHandle, ColliderHandle) {
        let body =
            RigidBodyBuilder::kinematic_position_based().pose(Pose::new(Vector::new(x, y), yaw));
        let mut collider = ColliderBuilder::cuboid(length / 2.0, width / 2.0)
            .sensor(false)
            .active_collision_types(ActiveCollisionTypes::all());
        if report_contacts {
            collider = collider.active_events(ActiveEvents::COLLISION_EVENTS);
        }
        self.world.insert(body, collider)
    }

    /// Removes a vehicle body and its collider.
    pub fn remove_vehicle(&mut self, body: RigidBodyHandle) {
        self.world.remove_body_with_colliders(body, true);
    }

    /// Sets where a body will be after the next step.
    pub fn set_next_pose(&mut self, body: RigidBodyHandle, x: f32, y: f32, yaw: f32) {
        if let Some(b) = self.world.bodies.get_mut(body) {
            b.set_next_kinematic_position(Pose::new(Vector::new(x, y), yaw));
        }
    }

    /// Steps the physics and returns the collider pairs that started touching.
    pub fn step(&mut self) -> Vec<(ColliderHandle, ColliderHandle)> {
        self.world.step_with_events(&(), &self.log);
        std::mem::take(&mut *self.log.started.lock().expect("contact log"))
    }

    /// Body-to-body distance (m) between two colliders at their current poses; 0 when they touch,
    /// infinite when either is gone.
    pub fn gap(&self, a: ColliderHandle, b: ColliderHandle) -> f32 {
        let (Some(ca), Some(cb)) = (self.world.colliders.get(a), self.world.colliders.get(b))
        else {
            return f32::INFINITY;
        };
        rapier2d::parry::query::distance(ca.position(), ca.shape(), cb.position(), cb.shape())
            .map(|d| d.distance)
            .unwrap_or(f32::INFINITY)
    }
}
