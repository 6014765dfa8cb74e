//! The game, frame by frame: the teams plan, the robots move as the tag game's do, the ball is
//! kicked, carried, rolls and bounces, and the referee stops and restarts play.

use glam::DVec2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use crate::activity::AgentActivity;
use crate::ball_motion::{self, BallState, Crossing};
use crate::field_geometry::{attack_sign, outside_defense_areas, robot_bounds};
use crate::referee::{self, Phase, Restart};
use crate::skills::{Drive, dribbler_point};
use crate::soccer_config::{SoccerConfig, SoccerConfigError};
use crate::tactics::{self, Kick, KickKind, PassInFlight, Situation, TeamMemory};
use seeker_tagworld::{Motors, RobotState, physics};

/// Something that happened in a frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum GameEvent {
    /// `robot` kicked the ball at `speed_mm_s`.
    Kick {
        robot: usize,
        speed_mm_s: f64,
        kind: KickKind,
    },
    /// `robot`'s dribbler took the ball, loose or from an opponent's.
    Catch { robot: usize, from: Option<usize> },
    /// The ball hit `robot` anywhere but its dribbler.
    Touch { robot: usize },
    /// The ball left the field.
    Out { crossing: Crossing },
    /// `team` scored.
    Goal { team: usize },
    /// The holder carried the ball further than the rules allow.
    ExcessiveDribbling { robot: usize },
    /// Play stopped for a restart.
    Stopped {
        restart: Restart,
        team: Option<usize>,
    },
    /// Play started again.
    Started { restart: Restart },
}

/// The whole game in one frame: the truth a recording stores and the labels a model learns.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SoccerSnapshot {
    pub frame: u64,
    /// s since the game began.
    pub t: f64,
    /// Blue's robots first (its goalie at 0), then yellow's (its goalie at `robots_per_team`).
    pub robots: Vec<RobotState>,
    pub robots_per_team: usize,
    pub ball: BallState,
    /// The robot whose dribbler holds the ball.
    pub ball_holder: Option<usize>,
    /// Every robot's activity this frame, as its team's plays gave it.
    pub activities: Vec<AgentActivity>,
    pub phase: Phase,
    /// Goals, blue's then yellow's.
    pub score: [u32; 2],
    /// The robot that touched the ball last.
    pub last_touch: Option<usize>,
    pub events: Vec<GameEvent>,
}

impl SoccerSnapshot {
    /// The team (0 blue, 1 yellow) of robot `i`.
    pub fn team_of(&self, i: usize) -> usize {
        i / self.robots_per_team
    }
}

#[derive(Debug, Clone)]
struct Player {
    state: RobotState,
    motors: Motors,
}

/// A seeded robot-soccer game.
#[derive(Debug, Clone)]
pub struct SoccerWorld {
    cfg: SoccerConfig,
    rng: ChaCha8Rng,
    players: Vec<Player>,
    ball: BallState,
    holder: Option<usize>,
    /// Where the holder took the ball, for the rules' dribbling limit.
    caught_at: DVec2,
    held_frames: u32,
    /// The last kicker may not take the ball again until another robot touches it or this
    /// many frames pass.
    kicker_barred: Option<(usize, u32)>,
    pass: Option<PassInFlight>,
    last_touch: Option<usize>,
    phase: Phase,
    /// Frames without progress: a still ball in play, or a restart not taken.
    idle_frames: u64,
    score: [u32; 2],
    memory: [TeamMemory; 2],
    frame: u64,
    last: SoccerSnapshot,
}

/// Frames a kicker is barred from its own ball if no one else touches it.
const KICKER_BARRED_FRAMES: u32 = 30;
/// A ball slower than this, held by no one, makes no progress, mm/s.
const STILL_BALL_MM_S: f64 = 100.0;

impl SoccerWorld {
    /// A game at its first kick-off (blue's), robots spread over their halves.
    pub fn new(cfg: SoccerConfig, seed: u64) -> Result<Self, SoccerConfigError> {
        cfg.validate()?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let gain_noise = match cfg.motion.dynamics {
            seeker_tagworld::Dynamics::Real(real) => {
                Normal::new(1.0, real.gain_sigma.max(0.0)).ok()
            }
            seeker_tagworld::Dynamics::Ideal => None,
        };
        let n = cfg.robots_per_team;
        let mut players = Vec::with_capacity(cfg.robots());
        for team in 0..2 {
            let own = -attack_sign(team);
            for k in 0..n {
                let pos = if k == 0 {
                    DVec2::new(own * (cfg.field.half_length() - 300.0), 0.0)
                } else {
                    // Rows across the own half, jittered.
                    let rows = n.div_ceil(3).max(1);
                    let row = (k - 1) / 3;
                    let col = (k - 1) % 3;
                    let depth = (row as f64 + 1.0) / (rows as f64 + 1.0);
                    let x = own * (cfg.field.half_length() * (1.0 - depth) - 400.0).max(800.0);
                    let y = (col as f64 - 1.0) * cfg.field.width_mm * 0.3;
                    let jitter = DVec2::new(
                        rng.random_range(-250.0..250.0),
                        rng.random_range(-250.0..250.0),
                    );
                    outside_defense_areas(
                        &cfg.field,
                        DVec2::new(x, y) + jitter,
                        cfg.robot_radius_mm + 100.0,
                    )
                };
                let gain = gain_noise.map_or(1.0, |g| g.sample(&mut rng).clamp(0.5, 1.5));
                players.push(Player {
                    state: RobotState {
                        pos,
                        vel: DVec2::ZERO,
                        theta: if own < 0.0 { 0.0 } else { std::f64::consts::PI },
                        omega: 0.0,
                    },
                    motors: Motors::new(gain),
                });
            }
        }
        let phase = Phase::Stop {
            frames_left: cfg.stop_frames(),
            restart: Restart::KickOff,
            team: Some(crate::field_geometry::BLUE),
        };
        let ball = BallState {
            pos: DVec2::ZERO,
            vel: DVec2::ZERO,
        };
        let mut world = Self {
            cfg,
            rng,
            players,
            ball,
            holder: None,
            caught_at: DVec2::ZERO,
            held_frames: 0,
            kicker_barred: None,
            pass: None,
            last_touch: None,
            phase,
            idle_frames: 0,
            score: [0, 0],
            memory: Default::default(),
            frame: 0,
            last: SoccerSnapshot {
                frame: 0,
                t: 0.0,
                robots: Vec::new(),
                robots_per_team: n,
                ball,
                ball_holder: None,
                activities: Vec::new(),
                phase,
                score: [0, 0],
                last_touch: None,
                events: Vec::new(),
            },
        };
        let plans = world.plan_frame();
        world.last = world.snapshot(plans.1, Vec::new());
        Ok(world)
    }

    pub fn config(&self) -> &SoccerConfig {
        &self.cfg
    }

    /// The frame last stepped to (the kick-off's stop before the first step).
    pub fn snapshot_ref(&self) -> &SoccerSnapshot {
        &self.last
    }

    /// `n` frames, in order.
    pub fn run(&mut self, n: usize) -> Vec<SoccerSnapshot> {
        (0..n).map(|_| self.step().clone()).collect()
    }

    /// Both teams' orders for the frame about to be played, with every robot's activity.
    fn plan_frame(&mut self) -> (Vec<Drive>, Vec<AgentActivity>, Option<Kick>) {
        let robots: Vec<RobotState> = self.players.iter().map(|p| p.state).collect();
        let situation = Situation {
            cfg: &self.cfg,
            robots: &robots,
            ball: self.ball,
            holder: self.holder,
            phase: self.phase,
            pass: self.pass,
            last_touch: self.last_touch,
            frame: self.frame,
            dribbled_mm: self.ball.pos.distance(self.caught_at),
            held_frames: self.held_frames,
        };
        let mut drives = Vec::with_capacity(robots.len());
        let mut activities = Vec::with_capacity(robots.len());
        let mut kick = None;
        for team in 0..2 {
            let orders = tactics::plan(team, &situation, &mut self.memory[team], &mut self.rng);
            debug_assert_eq!(orders.orders.len(), self.cfg.robots_per_team);
            for (robot, drive, activity) in orders.orders {
                debug_assert_eq!(robot, drives.len());
                drives.push(drive);
                activities.push(activity);
            }
            kick = kick.or(orders.kick);
        }
        (drives, activities, kick)
    }

    /// Plays one frame.
    pub fn step(&mut self) -> &SoccerSnapshot {
        let mut events = Vec::new();
        let (drives, activities, kick) = self.plan_frame();
        if let Some(kick) = kick.filter(|k| self.holder == Some(k.robot)) {
            self.kick(kick, &mut events);
        }
        self.move_robots(&drives);
        let from = self.ball.pos;
        self.move_ball(&mut events);
        self.referee(from, &mut events);
        self.frame += 1;
        self.last = self.snapshot(activities, events);
        &self.last
    }

    /// The kick leaves the dribbler with the world's error on its direction and speed, at
    /// most the rules' top speed.
    fn kick(&mut self, kick: Kick, events: &mut Vec<GameEvent>) {
        let cfg = &self.cfg;
        let direction_error =
            Normal::new(0.0, cfg.kick_direction_sigma_rad).map_or(0.0, |n| n.sample(&mut self.rng));
        let speed_error =
            Normal::new(0.0, cfg.kick_speed_sigma).map_or(0.0, |n| n.sample(&mut self.rng));
        let speed = (kick.speed * (1.0 + speed_error)).clamp(0.0, cfg.max_kick_speed_mm_s);
        self.ball.vel = DVec2::from_angle(kick.direction + direction_error) * speed;
        self.holder = None;
        self.kicker_barred = Some((kick.robot, KICKER_BARRED_FRAMES));
        self.last_touch = Some(kick.robot);
        self.pass = match kick.kind {
            KickKind::Pass { to } => Some(PassInFlight {
                passer: kick.robot,
                receiver: to,
            }),
            KickKind::Shot => None,
        };
        events.push(GameEvent::Kick {
            robot: kick.robot,
            speed_mm_s: speed,
            kind: kick.kind,
        });
        if let Phase::Ready { restart, .. } = self.phase {
            self.phase = Phase::Running;
            self.idle_frames = 0;
            events.push(GameEvent::Started { restart });
        }
    }

    fn move_robots(&mut self, drives: &[Drive]) {
        let limits = self.cfg.limits();
        for (player, drive) in self.players.iter_mut().zip(drives) {
            let to_target = drive.target - player.state.pos;
            let speed = physics::braking_speed(to_target.length(), &limits).min(drive.max_speed);
            player
                .motors
                .steer(to_target.normalize_or_zero() * speed, &limits);
            physics::actuate(
                &mut player.state,
                &mut player.motors,
                false,
                Some(drive.heading),
                &limits,
                &mut self.rng,
            );
        }
        let mut states: Vec<RobotState> = self.players.iter().map(|p| p.state).collect();
        physics::integrate(&mut states, limits.dt);
        for s in &mut states {
            s.theta = physics::wrap_angle(s.theta);
        }
        physics::resolve_contacts(
            &mut states,
            2.0 * self.cfg.robot_radius_mm,
            robot_bounds(&self.cfg),
            None,
        );
        for (player, state) in self.players.iter_mut().zip(states) {
            player.state = state;
        }
    }

    /// Whether robot `i`'s dribbler takes a ball at `ball`: within reach of its front, slow
    /// enough relative to it, and in front of it.
    fn dribbler_takes(&self, i: usize, ball: &BallState) -> bool {
        let cfg = &self.cfg;
        let robot = &self.players[i].state;
        let front = dribbler_point(cfg, robot);
        if front.distance(ball.pos) > cfg.dribbler_reach_mm {
            return false;
        }
        if (ball.vel - robot.vel).length() > cfg.dribbler_catch_speed_mm_s {
            return false;
        }
        let to_ball = ball.pos - robot.pos;
        DVec2::from_angle(robot.theta).angle_to(to_ball).abs() <= cfg.dribbler_half_angle_rad
    }

    fn may_take(&self, i: usize) -> bool {
        if self.kicker_barred.is_some_and(|(k, _)| k == i) {
            return false;
        }
        match self.phase {
            Phase::Stop { .. } => false,
            Phase::Ready { team, .. } => i / self.cfg.robots_per_team == team,
            Phase::Running => true,
        }
    }

    fn move_ball(&mut self, events: &mut Vec<GameEvent>) {
        let cfg = self.cfg;
        if let Some((k, left)) = self.kicker_barred {
            self.kicker_barred = (left > 1).then_some((k, left - 1));
        }
        if matches!(self.phase, Phase::Stop { .. }) {
            return; // The ball lies where it was placed.
        }
        if let Some(h) = self.holder {
            let holder = self.players[h].state;
            self.ball.pos = dribbler_point(&cfg, &holder);
            self.ball.vel = holder.vel;
            self.held_frames += 1;
            // An opponent's dribbler on the ball takes it.
            let thief = (0..self.players.len()).find(|&j| {
                j / cfg.robots_per_team != h / cfg.robots_per_team
                    && self.may_take(j)
                    && self.dribbler_takes(j, &self.ball)
            });
            if let Some(j) = thief {
                self.take(j, Some(h), events);
                self.kicker_barred = Some((h, KICKER_BARRED_FRAMES));
            }
            return;
        }
        ball_motion::roll(&mut self.ball, cfg.ball_deceleration_mm_s2, cfg.dt());
        let mut order: Vec<usize> = (0..self.players.len()).collect();
        order.sort_by(|&a, &b| {
            let da = self.players[a].state.pos.distance(self.ball.pos);
            let db = self.players[b].state.pos.distance(self.ball.pos);
            da.total_cmp(&db).then(a.cmp(&b))
        });
        let contact = cfg.robot_radius_mm + cfg.ball_radius_mm;
        for i in order {
            if self.may_take(i) && self.dribbler_takes(i, &self.ball) {
                self.take(i, None, events);
                return;
            }
            let robot = self.players[i].state;
            if ball_motion::bounce_off(
                &mut self.ball,
                robot.pos,
                robot.vel,
                contact,
                cfg.ball_restitution,
            ) {
                self.touched(i);
                events.push(GameEvent::Touch { robot: i });
            }
        }
        if self.ball.vel.length() < 1e-9 && self.pass.is_some() {
            self.pass = None;
        }
    }

    fn touched(&mut self, i: usize) {
        self.last_touch = Some(i);
        if self.kicker_barred.is_some_and(|(k, _)| k != i) {
            self.kicker_barred = None;
        }
        if self.pass.is_some_and(|p| p.passer != i) {
            self.pass = None;
        }
    }

    fn take(&mut self, i: usize, from: Option<usize>, events: &mut Vec<GameEvent>) {
        self.touched(i);
        self.holder = Some(i);
        self.pass = None;
        self.held_frames = 0;
        let robot = self.players[i].state;
        self.ball.pos = dribbler_point(&self.cfg, &robot);
        self.ball.vel = robot.vel;
        self.caught_at = self.ball.pos;
        events.push(GameEvent::Catch { robot: i, from });
    }

    /// The ball out of play, goals, the dribbling limit, the stop's and the restart's clocks.
    fn referee(&mut self, from: DVec2, events: &mut Vec<GameEvent>) {
        let cfg = self.cfg;
        match self.phase {
            Phase::Stop {
                frames_left,
                restart,
                team,
            } => {
                // The stop lasts its time and, as the game controller waits for robots, until
                // every robot keeps the restart's rules (10 s at most).
                let waited = self.idle_frames + 1 >= referee::no_progress_frames(&cfg);
                let done = frames_left <= 1 && (self.robots_placed() || waited);
                self.phase = if !done {
                    Phase::Stop {
                        frames_left: frames_left.saturating_sub(1),
                        restart,
                        team,
                    }
                } else {
                    match team {
                        Some(team) if restart != Restart::ForceStart => {
                            Phase::Ready { restart, team }
                        }
                        _ => {
                            events.push(GameEvent::Started {
                                restart: Restart::ForceStart,
                            });
                            Phase::Running
                        }
                    }
                };
                self.idle_frames = if done { 0 } else { self.idle_frames + 1 };
                return;
            }
            Phase::Ready { .. } | Phase::Running => {}
        }
        if let Some(crossing) =
            ball_motion::crossing(from, self.ball.pos, &cfg.field, cfg.ball_radius_mm)
        {
            events.push(GameEvent::Out { crossing });
            let last_team = self.last_touch.map(|t| t / cfg.robots_per_team);
            let (restart, team, spot) = referee::restart_after(crossing, last_team, &cfg);
            if let Crossing::Goal { side } = crossing {
                let scorer = 1 - crate::field_geometry::team_of_side(side);
                self.score[scorer] += 1;
                events.push(GameEvent::Goal { team: scorer });
            }
            self.stop(restart, Some(team), spot, events);
            return;
        }
        if let Some(h) = self.holder
            && self.ball.pos.distance(self.caught_at) > cfg.max_dribble_mm
        {
            events.push(GameEvent::ExcessiveDribbling { robot: h });
            let other = 1 - h / cfg.robots_per_team;
            let spot = self.placement(self.ball.pos);
            self.stop(Restart::FreeKick, Some(other), spot, events);
            return;
        }
        let still = self.holder.is_none() && self.ball.vel.length() < STILL_BALL_MM_S;
        let waiting = matches!(self.phase, Phase::Ready { .. });
        self.idle_frames = if still || waiting {
            self.idle_frames + 1
        } else {
            0
        };
        if self.idle_frames >= referee::no_progress_frames(&cfg) {
            let spot = self.placement(self.ball.pos);
            self.stop(Restart::ForceStart, None, spot, events);
        }
    }

    /// Whether every robot keeps the stop distance from the ball and, at a kick-off, its own
    /// half, the team not kicking off out of the centre circle too.
    fn robots_placed(&self) -> bool {
        let Phase::Stop { restart, team, .. } = self.phase else {
            return true;
        };
        let cfg = &self.cfg;
        self.players.iter().enumerate().all(|(i, p)| {
            let pos = p.state.pos;
            let robot_team = i / cfg.robots_per_team;
            let clear = pos.distance(self.ball.pos) >= cfg.stop_distance_mm + cfg.robot_radius_mm;
            let kick_off = restart != Restart::KickOff
                || (pos.x * attack_sign(robot_team) <= -cfg.robot_radius_mm
                    && (team == Some(robot_team)
                        || pos.length()
                            >= cfg.field.centre_circle_radius_mm + cfg.robot_radius_mm));
            clear && kick_off
        })
    }

    /// Where a ball is placed for a restart at `p`: inside the field and out of the defense
    /// areas.
    fn placement(&self, p: DVec2) -> DVec2 {
        let f = &self.cfg.field;
        let inset = self.cfg.touch_line_inset_mm;
        let inside = DVec2::new(
            p.x.clamp(-f.half_length() + inset, f.half_length() - inset),
            p.y.clamp(-f.half_width() + inset, f.half_width() - inset),
        );
        outside_defense_areas(f, inside, inset)
    }

    fn stop(
        &mut self,
        restart: Restart,
        team: Option<usize>,
        spot: DVec2,
        events: &mut Vec<GameEvent>,
    ) {
        self.phase = Phase::Stop {
            frames_left: self.cfg.stop_frames(),
            restart,
            team,
        };
        self.ball = BallState {
            pos: spot,
            vel: DVec2::ZERO,
        };
        self.holder = None;
        self.pass = None;
        self.kicker_barred = None;
        self.idle_frames = 0;
        events.push(GameEvent::Stopped { restart, team });
    }

    fn snapshot(&self, activities: Vec<AgentActivity>, events: Vec<GameEvent>) -> SoccerSnapshot {
        SoccerSnapshot {
            frame: self.frame,
            t: self.frame as f64 * self.cfg.dt(),
            robots: self.players.iter().map(|p| p.state).collect(),
            robots_per_team: self.cfg.robots_per_team,
            ball: self.ball,
            ball_holder: self.holder,
            activities,
            phase: self.phase,
            score: self.score,
            last_touch: self.last_touch,
            events,
        }
    }
}
