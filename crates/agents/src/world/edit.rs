//! Live edits of a running world: holds, obstacles, climbers' bodies and solvers.
//!
//! Each edit first checks that the scenario stays valid (so a wall saved after any run of
//! edits loads again), then changes the roadmap in place and repairs every climber's
//! D* Lite route from the edit's [`planner::Changes`], without a restart.

use glam::Vec2;
use ik::Solver;
use planner::{Changes, MilestoneId};

use super::{Agent, Phase, World};
use rand::RngExt;

use crate::body::Grip;
use crate::error::{Invalid, Item, invalid};
use crate::scenario::{BodySpec, HoldKind, HoldSpec, ObstacleSpec, v};
use crate::{AgentError, EventKind};

impl World {
    /// The milestone of the scenario's hold `index`.
    #[must_use]
    pub fn hold_milestone(&self, index: usize) -> Option<MilestoneId> {
        self.hold_ids.get(index).copied()
    }

    /// The scenario hold at a milestone, if it is one (sampled milestones are not).
    #[must_use]
    pub fn hold_at(&self, id: MilestoneId) -> Option<usize> {
        self.hold_ids.iter().position(|&h| h == id)
    }

    fn hold_id(&self, index: usize) -> Result<MilestoneId, AgentError> {
        self.hold_milestone(index).ok_or_else(|| {
            invalid(
                Item::Hold(index),
                format!("does not exist; the wall has {} holds", self.hold_ids.len()),
            )
        })
    }

    /// Who grips the milestone, if anyone.
    fn gripper(&self, id: MilestoneId) -> Option<&Agent> {
        self.agents
            .iter()
            .find(|a| a.body.limbs.iter().any(|l| l.grip == Some(Grip::Hold(id))))
    }

    /// Repairs every climber's route after a roadmap edit, and sizes the per-milestone
    /// tables to the roadmap.
    fn repair(&mut self, changes: &Changes) -> Result<(), AgentError> {
        let bound = self.roadmap.id_bound();
        self.slippery.resize(bound, false);
        self.occupancy.resize(bound, None);
        self.claims.resize(bound, None);
        self.replan_each(|a, roadmap, _| Ok(a.planner.apply(roadmap, changes)?))
    }

    /// Replans every climber that is not done with `plan`, counts the replan, lets a stuck
    /// climber go on if it has a route again, and says so in an event.
    fn replan_each(
        &mut self,
        mut plan: impl FnMut(&mut Agent, &planner::Roadmap, MilestoneId) -> Result<(), AgentError>,
    ) -> Result<(), AgentError> {
        for i in 0..self.agents.len() {
            let a = &mut self.agents[i];
            if matches!(a.phase, Phase::Done) {
                continue;
            }
            plan(a, &self.roadmap, self.finish)?;
            a.stats.replans += 1;
            // Plans made on the old wall are planned again (a motion under way finishes,
            // checked against the rock every tick), and the way back, made on it too, is
            // forgotten.
            a.plan.clear();
            a.forget_back();
            if a.active.is_none() {
                a.hop = None;
            }
            if matches!(a.phase, Phase::Stuck(_)) && self.roadmap.connected(a.at, self.finish) {
                a.phase = Phase::Idle;
                a.retries = 0;
                // Back on the wall: its holds are its own again.
                a.queued = 0.0;
                if std::mem::take(&mut a.freed) {
                    self.occupy_grips(i);
                }
            }
            self.emit(i, EventKind::Replan);
        }
        Ok(())
    }

    /// Adds a hold; returns its index in the scenario. Climbers replan at once.
    ///
    /// ```
    /// use agents::{HoldKind, HoldSpec, Scenario, World};
    /// let mut world = World::new(Scenario::load(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/walls/two-arm.ron"))?, 1)?;
    /// let before = world.roadmap().milestone_count();
    /// let index = world.add_hold(HoldSpec { pos: (7.5, 3.25), kind: HoldKind::Normal })?;
    /// assert_eq!(world.roadmap().milestone_count(), before + 1);
    /// assert_eq!(world.scenario().holds[index].pos, (7.5, 3.25));
    /// // A second finish is refused: a wall has exactly one.
    /// assert!(world.add_hold(HoldSpec { pos: (1.0, 1.0), kind: HoldKind::Finish }).is_err());
    /// # Ok::<(), agents::AgentError>(())
    /// ```
    ///
    /// # Errors
    /// [`AgentError::Invalid`] naming what is wrong: outside the bounds, inside an
    /// obstacle, on another hold, a second finish, a non-finite position.
    pub fn add_hold(&mut self, hold: HoldSpec) -> Result<usize, AgentError> {
        let mut candidate = self.scenario.clone();
        candidate.holds.push(hold);
        candidate.validate()?;
        let index = candidate.holds.len() - 1;
        let (id, changes) = self
            .roadmap
            .add_milestone(v(hold.pos))
            .map_err(|e| hold_error(index, e))?;
        self.scenario = candidate;
        self.hold_ids.push(id);
        self.repair(&changes)?;
        self.slippery[id.index()] = hold.kind == HoldKind::Slippery;
        Ok(index)
    }

    /// Moves hold `index` to `to`. A hold a climber grips cannot move; moving a climber's
    /// start hold moves its start with it.
    ///
    /// # Errors
    /// [`AgentError::Invalid`] naming what is wrong.
    pub fn move_hold(&mut self, index: usize, to: (f32, f32)) -> Result<(), AgentError> {
        let id = self.hold_id(index)?;
        if let Some(a) = self
            .gripper(id)
            .or_else(|| self.agents.iter().find(|a| a.at == id))
        {
            return Err(invalid(
                Item::Hold(index),
                format!(
                    "is held by agent '{}'; it can move once it is let go",
                    a.name()
                ),
            ));
        }
        let mut candidate = self.scenario.clone();
        let from = candidate.holds[index].pos;
        candidate.holds[index].pos = to;
        for a in &mut candidate.agents {
            if a.start == from {
                a.start = to;
            }
        }
        candidate.validate()?;
        let changes = self
            .roadmap
            .move_milestone(id, v(to))
            .map_err(|e| hold_error(index, e))?;
        for (agent, spec) in self.agents.iter_mut().zip(&candidate.agents) {
            agent.spec.start = spec.start;
        }
        self.scenario = candidate;
        self.repair(&changes)
    }

    /// Removes hold `index` and returns it. The finish, a climber's start hold, a hold a
    /// climber grips or stands on cannot be removed.
    ///
    /// # Errors
    /// [`AgentError::Invalid`] naming what is wrong.
    pub fn remove_hold(&mut self, index: usize) -> Result<HoldSpec, AgentError> {
        let id = self.hold_id(index)?;
        let hold = self.scenario.holds[index];
        if hold.kind == HoldKind::Finish {
            return Err(invalid(
                Item::Hold(index),
                "is the finish; make another hold the finish first",
            ));
        }
        if let Some(a) = self.scenario.agents.iter().find(|a| a.start == hold.pos) {
            return Err(invalid(
                Item::Hold(index),
                format!("is where agent '{}' starts", a.name),
            ));
        }
        if let Some(a) = self
            .gripper(id)
            .or_else(|| self.agents.iter().find(|a| a.at == id))
        {
            return Err(invalid(
                Item::Hold(index),
                format!("is held by agent '{}'", a.name()),
            ));
        }
        let mut candidate = self.scenario.clone();
        candidate.holds.remove(index);
        candidate.validate()?;
        let changes = self
            .roadmap
            .remove_milestone(id)
            .map_err(|e| hold_error(index, e))?;
        self.scenario = candidate;
        self.hold_ids.remove(index);
        self.slippery[id.index()] = false;
        self.repair(&changes)?;
        Ok(hold)
    }

    /// Sets what hold `index` is. Making a hold the finish turns the old finish into a
    /// normal hold and sends every climber that is not done to the new one.
    ///
    /// # Errors
    /// [`AgentError::Invalid`] when the finish would be left with no successor.
    pub fn set_hold_kind(&mut self, index: usize, kind: HoldKind) -> Result<(), AgentError> {
        let id = self.hold_id(index)?;
        let old = self.scenario.holds[index].kind;
        if old == kind {
            return Ok(());
        }
        if old == HoldKind::Finish {
            return Err(invalid(
                Item::Hold(index),
                "is the finish; make another hold the finish instead",
            ));
        }
        let mut candidate = self.scenario.clone();
        if kind == HoldKind::Finish {
            for h in &mut candidate.holds {
                if h.kind == HoldKind::Finish {
                    h.kind = HoldKind::Normal;
                }
            }
        }
        candidate.holds[index].kind = kind;
        candidate.validate()?;
        self.scenario = candidate;
        self.slippery[id.index()] = kind == HoldKind::Slippery;
        if kind == HoldKind::Finish {
            self.finish = id;
            self.replan_each(|a, roadmap, finish| {
                a.planner = planner::DStarLite::new(roadmap, a.at, finish)?;
                a.backed.clear();
                for &s in &a.known_slippery {
                    let blocked = a.planner.block(roadmap, s);
                    super::planner_updated(blocked, "blocking a known slippery hold");
                }
                a.refused.clear();
                if !roadmap.connected(a.at, finish) {
                    a.phase = Phase::Stuck(super::StuckReason::NoRoute {
                        refused_hops: a.stats.refused_hops,
                        slippery_holds: a.known_slippery.len() as u32,
                        last: a.last_refusal,
                    });
                }
                Ok(())
            })?;
        }
        Ok(())
    }

    /// Adds an obstacle; returns its index. It may not cover a hold.
    ///
    /// # Errors
    /// [`AgentError::Invalid`] naming what is wrong (a bad radius or margin, a covered
    /// hold).
    pub fn add_obstacle(&mut self, obstacle: ObstacleSpec) -> Result<usize, AgentError> {
        let mut candidate = self.scenario.clone();
        candidate.obstacles.push(obstacle);
        let index = candidate.obstacles.len() - 1;
        let planned = self.check_obstacles(&candidate, index)?;
        let (_, changes) = self.roadmap.add_obstacle(planned)?;
        self.scenario = candidate;
        self.repair(&changes)?;
        Ok(index)
    }

    /// Replaces obstacle `index` (to move it, resize it or change its margin).
    ///
    /// # Errors
    /// As [`World::add_obstacle`], and for an unknown index.
    pub fn replace_obstacle(
        &mut self,
        index: usize,
        obstacle: ObstacleSpec,
    ) -> Result<(), AgentError> {
        let mut candidate = self.scenario.clone();
        let slot = candidate
            .obstacles
            .get_mut(index)
            .ok_or_else(|| invalid(Item::Obstacle(index), "does not exist"))?;
        *slot = obstacle;
        let planned = self.check_obstacles(&candidate, index)?;
        let changes = self.roadmap.replace_obstacle(index, planned)?;
        self.scenario = candidate;
        self.repair(&changes)
    }

    /// Removes obstacle `index` and returns it.
    ///
    /// # Errors
    /// [`AgentError::Invalid`] for an unknown index.
    pub fn remove_obstacle(&mut self, index: usize) -> Result<ObstacleSpec, AgentError> {
        if index >= self.scenario.obstacles.len() {
            return Err(invalid(Item::Obstacle(index), "does not exist"));
        }
        let (_, changes) = self.roadmap.remove_obstacle(index)?;
        let old = self.scenario.obstacles.remove(index);
        self.repair(&changes)?;
        Ok(old)
    }

    /// Validates a candidate scenario whose obstacle `index` changed, and returns that
    /// obstacle for the planner; refuses one that covers a hold or a climber.
    fn check_obstacles(
        &self,
        candidate: &crate::Scenario,
        index: usize,
    ) -> Result<planner::Obstacle, AgentError> {
        // A covered hold first: the message names the hold, where validation would name
        // only the climber starting on it.
        let planned = candidate.planner_obstacles()?[index];
        for (h, hold) in candidate.holds.iter().enumerate() {
            if planned.contains(v(hold.pos)) {
                return Err(invalid(
                    Item::Obstacle(index),
                    format!(
                        "would cover hold {h} at ({:.1}, {:.1})",
                        hold.pos.0, hold.pos.1
                    ),
                ));
            }
        }
        candidate.validate()?;
        for a in &self.agents {
            if a.body.segments().any(|(p, q)| planned.blocks(p, q)) {
                return Err(invalid(
                    Item::Obstacle(index),
                    format!("would go through agent '{}'", a.name()),
                ));
            }
        }
        Ok(planned)
    }

    /// Switches a climber's IK solver (by its id, as in scenario files).
    ///
    /// # Errors
    /// [`AgentError::Invalid`] for an unknown solver or one its body cannot use (the
    /// closed form needs 2-link limbs); [`AgentError::UnknownAgent`].
    pub fn set_solver(&mut self, agent: usize, solver: Solver) -> Result<(), AgentError> {
        let mut candidate = self.scenario.clone();
        candidate
            .agents
            .get_mut(agent)
            .ok_or(AgentError::UnknownAgent(agent))?
            .solver = solver;
        candidate.validate()?;
        self.scenario = candidate;
        let a = &mut self.agents[agent];
        a.solver = solver;
        a.spec.solver = solver;
        Ok(())
    }

    /// Gives a climber a new body (link counts and lengths, offsets) at its current hold;
    /// it lets go, hangs from that hold with the new body and climbs on.
    ///
    /// ```
    /// use agents::{BodySpec, Scenario, World};
    /// let mut world = World::new(Scenario::load(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/walls/worm.ron"))?, 1)?;
    /// world.set_body(0, BodySpec::Worm { links: vec![3.0; 6] })?;
    /// assert_eq!(world.agents()[0].body().limbs[0].chain.len(), 6);
    /// assert!(world.set_body(0, BodySpec::Worm { links: vec![3.0, 0.0] }).is_err());
    /// # Ok::<(), agents::AgentError>(())
    /// ```
    ///
    /// # Errors
    /// [`AgentError::Invalid`] for a bad body (a zero or non-finite length, a solver it
    /// cannot use); [`AgentError::UnknownAgent`].
    pub fn set_body(&mut self, agent: usize, body: BodySpec) -> Result<(), AgentError> {
        let mut candidate = self.scenario.clone();
        candidate
            .agents
            .get_mut(agent)
            .ok_or(AgentError::UnknownAgent(agent))?
            .body = body.clone();
        candidate.validate()?;
        let at = self.agents[agent].at;
        let p = self
            .roadmap
            .position(at)
            .ok_or(AgentError::UnknownAgent(agent))?;
        let a = &mut self.agents[agent];
        let solver = a.solver;
        let new_body = crate::gait::start_body(
            &mut crate::gait::Ctx {
                roadmap: &self.roadmap,
                spec: &body,
                tuning: &a.spec.tuning,
                solver,
                wind: Vec2::ZERO,
                rng: &mut a.rng,
                foothold: &|_| true,
                crossings: crate::gait::Crossings::Any,
                crossed_through: 0,
                roundabout: true,
            },
            at,
            p,
        )
        .map_err(|e| {
            invalid(
                Item::Agent {
                    index: agent,
                    name: a.spec.name.clone(),
                },
                format!("the new body has no pose on its hold clear of the obstacles: {e}"),
            )
        })?;
        self.scenario = candidate;
        self.free_holds(agent);
        let a = &mut self.agents[agent];
        let first_hand = usize::from(a.rng.random_bool(0.5));
        a.gait = crate::gait::Gait::of(&body, first_hand);
        a.spec.body = body;
        a.body = new_body;
        a.plan.clear();
        a.forget_back();
        a.active = None;
        a.hop = None;
        if !a.is_over() {
            a.phase = Phase::Idle;
        }
        self.occupy_grips(agent);
        Ok(())
    }
}

fn hold_error(index: usize, e: planner::PlannerError) -> AgentError {
    match e {
        planner::PlannerError::InsideObstacle { obstacle, .. } => invalid(
            Item::Hold(index),
            format!("would lie inside obstacle {obstacle}"),
        ),
        planner::PlannerError::DuplicateHold { .. } => invalid(
            Item::Hold(index),
            "would be at the same place as another milestone",
        ),
        other => AgentError::Planner(other),
    }
}

impl World {
    /// Sets a climber's own colour (sRGB, 0 to 1); the drawn colour still fades with
    /// energy.
    ///
    /// # Errors
    /// [`AgentError::Invalid`] for a channel outside 0 to 1; [`AgentError::UnknownAgent`].
    pub fn set_color(&mut self, agent: usize, color: [f32; 3]) -> Result<(), AgentError> {
        if !color.iter().all(|c| (0.0..=1.0).contains(c)) {
            return Err(Invalid::new(
                Item::Agent {
                    index: agent,
                    name: self
                        .agents
                        .get(agent)
                        .map_or_else(String::new, |a| a.spec.name.clone()),
                },
                "must have each channel from 0 to 1",
            )
            .field("color")
            .value(format!("{color:?}"))
            .into());
        }
        let a = self
            .agents
            .get_mut(agent)
            .ok_or(AgentError::UnknownAgent(agent))?;
        a.color = color;
        a.spec.color = Some(color);
        self.scenario.agents[agent].color = Some(color);
        Ok(())
    }
}
