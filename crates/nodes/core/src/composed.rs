//! The four cores in one place, their messages passed in memory: what
//! `launch --composed` runs (as an rclcpp component container with
//! intra-process communication), and what the virtual-time tests drive.
//!
//! Every message a core says is also handed out ([`NodeSet::drain`]) for
//! the shell to publish on DDS (tools see the same graph) and for the tests
//! to inspect. The plant's state reaches the controllers as the values
//! themselves; the grade and the heading as the nodes read them from their
//! orientation quaternions ([`wl_attitude::grade_read`],
//! [`wl_attitude::heading_read`]), which the batch simulator reads too, so
//! lockstep in memory is the batch simulator's run bit for bit, and so are
//! the four processes over DDS.

use crate::controller::{ControllerCore, ControllerMsg};
use crate::optimizer::OptimizerCore;
use crate::pitch::{PitchCore, PitchMsg};
use crate::plant::{PlantCore, PlantMsg};
use crate::report::Out;
use crate::{DriveCommand, RunConfig, Rx, SourceId, Stamp, Twist};
use std::time::Duration;

/// The nodes of the set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Node {
    /// `plant_sim`.
    Plant,
    /// `power_optimizer`.
    Optimizer,
    /// `cruise_controller`.
    Controller,
    /// `terrain_pitch`.
    Pitch,
}

/// One thing a node of the set said.
#[derive(Debug, Clone, PartialEq)]
pub enum Said {
    /// By the plant.
    Plant(Out<PlantMsg>),
    /// By the optimiser.
    Optimizer(Out<DriveCommand>),
    /// By the controller.
    Controller(Out<ControllerMsg>),
    /// By terrain_pitch.
    Pitch(Out<PitchMsg>),
}

/// The four cores, wired.
#[derive(Debug)]
pub struct NodeSet {
    /// `plant_sim`.
    pub plant: PlantCore,
    /// `power_optimizer`.
    pub optimizer: OptimizerCore,
    /// `cruise_controller`.
    pub controller: ControllerCore,
    /// `terrain_pitch`.
    pub pitch: PitchCore,
    /// Nodes that hear and say nothing (a test's hung or dead process).
    pub paused: Vec<Node>,
    /// Rounds of message passing per [`Self::route`] (`None`: until all
    /// are quiet). In lockstep a round is one control period, so a shell
    /// that publishes between rounds keeps its other inputs (and Ctrl-C)
    /// served while the run goes on.
    pub rounds: Option<usize>,
    /// The writer each node's messages come from, in [`Node`] order (in
    /// memory: unnamed; a test names them to restart a node as a new one).
    pub sources: [SourceId; 4],
    said: Vec<Said>,
}

impl NodeSet {
    /// The set for the run `run` (each core gets its own copy).
    pub fn new(run: RunConfig) -> Self {
        Self::of([run.clone(), run.clone(), run.clone(), run])
    }

    /// The set from each node's own run (plant, optimiser, controller,
    /// terrain_pitch: as each loaded its parameters).
    pub fn of(runs: [RunConfig; 4]) -> Self {
        let [plant, optimizer, controller, pitch] = runs;
        Self {
            plant: PlantCore::new(plant),
            optimizer: OptimizerCore::new(optimizer),
            controller: ControllerCore::new(controller),
            pitch: PitchCore::new(pitch),
            paused: Vec::new(),
            rounds: None,
            sources: [SourceId::default(); 4],
            said: Vec::new(),
        }
    }

    /// Messages wait to be passed on (a [`Self::route`] stopped at its rounds).
    pub fn busy(&mut self) -> bool {
        !(self.plant.outbox().is_empty()
            && self.optimizer.outbox().is_empty()
            && self.controller.outbox().is_empty()
            && self.pitch.outbox().is_empty())
    }

    /// The plant's control-period timer alone.
    pub fn tick_plant(&mut self, now: Duration) {
        if self.up(Node::Plant) {
            self.plant.on_tick(now);
        }
        self.route(now);
    }

    /// The controller's watchdog timer alone.
    pub fn tick_controller(&mut self, now: Duration) {
        if self.up(Node::Controller) {
            self.controller.on_tick(now);
        }
        self.route(now);
    }

    fn up(&self, n: Node) -> bool {
        !self.paused.contains(&n)
    }

    /// The clock starts at `now`.
    pub fn start(&mut self, now: Duration) {
        self.plant.on_start(now);
    }

    /// The control period's timers (the plant's tick, the controller's watchdog).
    pub fn tick(&mut self, now: Duration) {
        if self.up(Node::Plant) {
            self.plant.on_tick(now);
        }
        if self.up(Node::Controller) {
            self.controller.on_tick(now);
        }
        self.route(now);
    }

    /// The diagnostics period of every node.
    pub fn report(&mut self, now: Duration) {
        if self.up(Node::Plant) {
            self.plant.on_report(now);
        }
        if self.up(Node::Optimizer) {
            self.optimizer.on_report(now);
        }
        if self.up(Node::Controller) {
            self.controller.on_report(now);
        }
        if self.up(Node::Pitch) {
            self.pitch.on_report();
        }
        self.route(now);
    }

    /// A `/cmd_vel` from outside the set, to every node.
    pub fn cmd_vel(&mut self, now: Duration, tw: Twist, source_stamp: Option<Stamp>) {
        let rx = Rx::at(now);
        if self.up(Node::Plant) {
            self.plant.on_cmd_vel(rx, tw, source_stamp);
        }
        if self.up(Node::Optimizer) {
            self.optimizer.on_cmd_vel(rx, tw, source_stamp);
        }
        if self.up(Node::Controller) {
            self.controller.on_cmd_vel(rx, tw, source_stamp);
        }
        self.route(now);
    }

    /// Everything said since the last drain, oldest first.
    pub fn drain(&mut self) -> std::vec::Drain<'_, Said> {
        self.said.drain(..)
    }

    /// Passes what the cores said to the cores that read it, until all are
    /// quiet (in lockstep one event runs the whole loop of a period).
    pub fn route(&mut self, now: Duration) {
        let from = |n: Node| Rx {
            now,
            source: self.sources[n as usize],
        };
        let (rx_plant, rx_opt, rx_ctl, rx_pitch) = (
            from(Node::Plant),
            from(Node::Optimizer),
            from(Node::Controller),
            from(Node::Pitch),
        );
        let mut left = self.rounds.unwrap_or(usize::MAX);
        while left > 0 {
            left -= 1;
            let mut quiet = true;
            let said: Vec<_> = self.plant.outbox().drain().collect();
            for o in said {
                quiet = false;
                if let Out::Publish(PlantMsg::State { sample, odom, .. }) = &o {
                    if self.up(Node::Optimizer) {
                        self.optimizer.on_state(rx_plant, *sample);
                    }
                    // As the nodes read /odom: grade and heading through
                    // its orientation quaternion.
                    if self.up(Node::Pitch) {
                        let yaw = wl_attitude::heading_read(odom.grade_rad, odom.yaw_rad);
                        self.pitch
                            .on_odom(rx_plant, odom.stamp, odom.speed_mps, yaw);
                    }
                    if self.up(Node::Controller) {
                        if self.controller.reads_odom() {
                            let g = wl_attitude::grade_read(odom.grade_rad, odom.yaw_rad);
                            let (s, v) = (odom.stamp, odom.speed_mps);
                            self.controller.on_odom(rx_plant, s, v, g);
                        }
                        self.controller.on_state(rx_plant, *sample);
                    }
                }
                self.said.push(Said::Plant(o));
            }
            let said: Vec<_> = self.pitch.outbox().drain().collect();
            for o in said {
                quiet = false;
                if let (
                    Out::Publish(PitchMsg::Imu {
                        stamp,
                        grade_rad,
                        yaw_rad,
                        ..
                    }),
                    true,
                ) = (&o, self.up(Node::Controller))
                {
                    // As the controller reads /imu's orientation.
                    let g = wl_attitude::grade_read(*grade_rad, *yaw_rad);
                    self.controller.on_imu(rx_pitch, *stamp, Ok(g));
                }
                self.said.push(Said::Pitch(o));
            }
            let said: Vec<_> = self.optimizer.outbox().drain().collect();
            for o in said {
                quiet = false;
                if let (Out::Publish(c), true) = (&o, self.up(Node::Controller)) {
                    self.controller.on_optimizer_command(rx_opt, Some(*c));
                }
                self.said.push(Said::Optimizer(o));
            }
            let said: Vec<_> = self.controller.outbox().drain().collect();
            for o in said {
                quiet = false;
                if let (Out::Publish(ControllerMsg::Command(c)), true) = (&o, self.up(Node::Plant))
                {
                    self.plant.on_command(rx_ctl, Some(*c));
                }
                self.said.push(Said::Controller(o));
            }
            if quiet {
                break;
            }
        }
    }
}
