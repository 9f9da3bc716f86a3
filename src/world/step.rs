//! The step loop: a tick of substeps, each deciding (trackers, IDM, MOBIL), acting (steering and
//! the bicycle model) and stepping the physics for contacts.

use super::traffic::{Contact, Driver, Vehicle, VehicleId, World};
use super::vehicle::{lookahead, pure_pursuit, wheelbase};

impl World<'_> {
    /// Advances one tick; returns the contacts that started during it, in order.
    pub fn step_tick(&mut self) -> Vec<Contact> {
        self.step_tick_observed(|_, _| {})
    }

    /// [`World::step_tick`], calling `observe` after every substep with the world and the
    /// contacts that substep started (for watchers that need every substep, as a merge's monitor
    /// does).
    pub fn step_tick_observed(
        &mut self,
        mut observe: impl FnMut(&World<'_>, &[Contact]),
    ) -> Vec<Contact> {
        let mut contacts = Vec::new();
        let n = self.config.substeps.max(1);
        let dt = self.config.tick_s / n as f32;
        for _ in 0..n {
            let started = self.substep(dt);
            observe(self, &started);
            contacts.extend(started);
        }
        contacts
    }

    /// Advances one substep of `dt` seconds and reports contacts that started: every active
    /// vehicle decides from the same state ([`World::decide`]), then all act
    /// ([`World::act`]), then the physics steps ([`World::step_physics`]).
    pub fn substep(&mut self, dt: f32) -> Vec<Contact> {
        let ids: Vec<VehicleId> = self
            .vehicles
            .iter()
            .filter(|v| v.active)
            .map(|v| v.id)
            .collect();
        let tracked = self.tracker_controls(&ids);
        let accs = self.decide(&ids, &tracked);
        self.act(&ids, &tracked, &accs, dt);
        self.step_physics(&ids, dt)
    }

    /// The trackers' controls (acceleration, steering) from the current state, for vehicles that
    /// follow a planned trajectory; `None` for the others.
    fn tracker_controls(&mut self, ids: &[VehicleId]) -> Vec<Option<(f32, f32)>> {
        ids.iter()
            .map(|&id| {
                let v = &mut self.vehicles[id];
                let state = v.state;
                v.tracker.as_mut().map(|t| t.control(&state))
            })
            .collect()
    }

    /// `f` of every active vehicle, `None` for the others, indexed by vehicle.
    fn per_active<T>(&self, f: impl Fn(&Vehicle) -> Option<T>) -> Vec<Option<T>> {
        self.vehicles
            .iter()
            .map(|v| v.active.then(|| f(v)).flatten())
            .collect()
    }

    /// Decides every vehicle's acceleration, and starts the lane changes MOBIL chooses, from the
    /// current state of everyone: nothing moves until every vehicle has decided, so each
    /// vehicle's junction view and yield are computed once (the yields read the views). A tracked
    /// vehicle takes the lower of its tracker's and IDM's acceleration; a MOBIL driver decides
    /// once per decision period.
    fn decide(&mut self, ids: &[VehicleId], tracked: &[Option<(f32, f32)>]) -> Vec<f32> {
        self.junction_views = Some(self.per_active(|v| self.junction_view_now(v)));
        self.yield_cache = Some(self.per_active(|v| self.junction_yield_now(v)));
        let mut accs = Vec::with_capacity(ids.len());
        let mut changes = Vec::new();
        let mut decided = Vec::new();
        for (k, &id) in ids.iter().enumerate() {
            let v = &self.vehicles[id];
            if let (Some((acc, _)), Some(t)) = (tracked[k], &v.tracker) {
                let idm = self.config.idm.acceleration(
                    v.model.length,
                    v.state.speed,
                    t.target_speed,
                    self.leader_of(id),
                );
                accs.push(acc.min(idm));
                continue;
            }
            let acc = match v.driver {
                Driver::Scripted => 0.0,
                Driver::Idm { desired_speed, .. } => {
                    let leader = self.leader_of(id);
                    self.config.idm.acceleration(
                        v.model.length,
                        v.state.speed,
                        desired_speed,
                        leader,
                    )
                }
            };
            accs.push(acc);
            if let Driver::Idm {
                desired_speed,
                mobil: true,
            } = v.driver
            {
                if v.lane_change.is_none() && v.mobil_timer <= 0.0 {
                    decided.push(id);
                    if let Some(target) = self.mobil_choice(id, desired_speed, acc) {
                        changes.push((id, target));
                    }
                }
            }
        }
        self.yield_cache = None;
        self.junction_views = None;
        for id in decided {
            self.vehicles[id].mobil_timer += self.config.mobil.decision_period_s;
        }
        for (id, target) in changes {
            self.start_lane_change(id, target, self.config.mobil.change_duration_s);
        }
        accs
    }

    /// Steers every vehicle along its path (its tracker's steering, or pure pursuit towards the
    /// lane-change offset) and integrates the bicycle model for `dt`; then refiles the vehicles
    /// by lane and station.
    fn act(&mut self, ids: &[VehicleId], tracked: &[Option<(f32, f32)>], accs: &[f32], dt: f32) {
        for (k, &id) in ids.iter().enumerate() {
            let v = &self.vehicles[id];
            let ahead = lookahead(v.state.speed);
            let offset = v.lane_change.map_or(v.keep_offset, |lc| {
                lc.offset_in(ahead / v.state.speed.max(1.0))
            });
            let wb = wheelbase(v.model.length);
            let steer = match tracked[k] {
                Some((_, steer)) => steer,
                None => pure_pursuit(&v.state, wb, self.path_point(id, ahead, offset)),
            };
            let v = &mut self.vehicles[id];
            v.state.advance(wb, accs[k], steer, dt);
            v.mobil_timer -= dt;
            if let Some(lc) = &mut v.lane_change {
                lc.advance(dt, v.state.speed);
                if lc.elapsed >= lc.duration {
                    v.lane_change = None;
                }
            }
            self.update_station(id);
        }
        self.refile();
    }

    /// Moves the physics bodies to the vehicles' new poses (removing those that left), advances
    /// the clock and returns the contacts that started, each pair once, in order; vehicles on
    /// different levels of a crossing never touch.
    fn step_physics(&mut self, ids: &[VehicleId], dt: f32) -> Vec<Contact> {
        for &id in ids {
            let v = &self.vehicles[id];
            if v.active {
                self.physics
                    .set_next_pose(v.body, v.state.x, v.state.y, v.state.yaw);
            } else {
                let body = v.body;
                self.physics.remove_vehicle(body);
            }
        }
        self.time += dt as f64;
        let mut contacts: Vec<Contact> = self
            .physics
            .step()
            .into_iter()
            .filter_map(|(a, b)| {
                let (a, b) = (*self.by_collider.get(&a)?, *self.by_collider.get(&b)?);
                (!self.levels_apart(a, b)).then_some((a.min(b), a.max(b)))
            })
            .collect();
        contacts.sort_unstable();
        contacts.dedup();
        contacts
    }
}
