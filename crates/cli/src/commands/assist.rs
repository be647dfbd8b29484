//! `rung assist --sim`: teleop assist in a browser against the simulated world, in process and
//! without DDS, for trying it on any machine. The trials' world of a seed (a ladder 1 m ahead),
//! its simulated robot answering the robot's mission in assist mode, the camera rendered at
//! `--fps`, all served to the page of `rung-web`; the judge's verdict after the lift.
//!
//! The loop runs on the simulator's clock, one control period at a time and never ahead of
//! the wall clock. Each period it takes the operator's requests, withdraws the motion when the
//! page's permit is gone (the base's twist zeroed and the arm's goal dropped before the robot
//! moves again), steps the motion, and renders a frame when one is due. While a frame renders
//! the simulator's clock stands still: the robot never moves more than one control period
//! between two checks of the permit.

use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Context;
use rung_hook::{Command, Ending, Event, Mission, MissionMode, RgbdFrame, TargetChoice};
use rung_robot::Pose2;
use rung_sim::{MotionStepper, SimRobot, StepOutcome, Trace, TrialRunner, TrialWorld};
use rung_web::{AssistPanel, OperatorRequest, Verdict, WebFront, WebSettings};

use super::stack_args::{SimArgs, StackArgs};

#[derive(clap::Args, Clone, Debug)]
pub struct AssistArgs {
    /// Run against the simulated world in process (no DDS). On a robot, the same page is
    /// served by `rung node --mode assist --web ADDR`.
    #[arg(long, required = true)]
    pub sim: bool,
    /// Serve the page here (port 0: a free one). Bound to 127.0.0.1 unless told otherwise.
    #[arg(long, default_value = "127.0.0.1:8765")]
    pub web: SocketAddr,
    /// The trial world: that of `rung trials --seed S --count 1`.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Every rung this diameter (mm) instead of the world's draw (the rest of the world as
    /// drawn).
    #[arg(long)]
    pub rung_diameter_mm: Option<f64>,
    /// Camera frames per second of the simulator's clock.
    #[arg(long, default_value_t = 10.0)]
    pub fps: f64,
    /// The operator's page loses the permit to move when its heartbeat is this late (s).
    #[arg(long, default_value_t = 0.5)]
    pub heartbeat_timeout_s: f64,
    #[command(flatten)]
    pub sim_config: SimArgs,
    #[command(flatten)]
    pub stack: StackArgs,
}

/// The simulated world and robot between control periods.
struct SimWorld<'a> {
    runner: &'a TrialRunner,
    world: TrialWorld,
    body: SimRobot,
    stepper: MotionStepper,
    seed: u64,
    frames: u64,
    trace: Option<(Pose2, Vec<f64>, Trace)>,
}

impl SimWorld<'_> {
    /// The camera's frame from where the robot truly stands, stamped, with the camera's pose
    /// in odom as the robot believes it. The scene is traced again only when the base moved.
    fn frame(&mut self) -> anyhow::Result<Arc<RgbdFrame>> {
        let (base, arm) = (self.body.base_true, self.body.arm_true());
        if self.trace.as_ref().is_none_or(|(at, held, _)| *at != base || *held != arm) {
            let traced = self.runner.sim.trace_from(&self.world, &base, &arm).context("rendering the camera")?;
            self.trace = Some((base, arm, traced));
        }
        let (_, _, traced) = self.trace.as_ref().expect("traced above");
        let sensed = traced.sense(self.seed, self.frames);
        self.frames += 1;
        Ok(Arc::new(RgbdFrame {
            depth: sensed.depth,
            color: Some(sensed.color),
            camera_odom: self.runner.stack.camera_in_odom(&self.body.base_odom),
            stamp_ns: (self.body.clock_s * 1e9) as i64,
        }))
    }

    /// Carries out the mission's command; a message when the robot could not.
    fn carry_out(&mut self, command: Command) -> Result<(), String> {
        match command {
            Command::Measure { .. } | Command::Confirm { .. } => {}
            Command::Drive { plan, .. } => self.stepper.drive(plan),
            Command::Arm { plan, phase } => self.stepper.arm(plan, phase)?,
            Command::Finish => self.stepper.stop(),
        }
        Ok(())
    }
}

/// Checks the arguments; an error names the flag and what to give.
fn check(args: &AssistArgs) -> anyhow::Result<()> {
    if !(args.fps.is_finite() && (0.5..=60.0).contains(&args.fps)) {
        anyhow::bail!("--fps {}: give 0.5 to 60 frames per second", args.fps);
    }
    if !(args.heartbeat_timeout_s.is_finite() && (0.1..=5.0).contains(&args.heartbeat_timeout_s)) {
        anyhow::bail!("--heartbeat-timeout-s {}: give 0.1 to 5 s", args.heartbeat_timeout_s);
    }
    if let Some(d) = args.rung_diameter_mm {
        if !(d.is_finite() && (5.0..=100.0).contains(&d)) {
            anyhow::bail!("--rung-diameter-mm {d}: give 5 to 100 mm");
        }
    }
    Ok(())
}

pub fn run(args: AssistArgs) -> anyhow::Result<()> {
    check(&args)?;
    let (config, sensor) = args.sim_config.simulator_parts(&args.stack.config_dir)?;
    let stack = args.stack.load()?;
    let runner = TrialRunner::new(config, sensor, &stack)?;
    let world = match args.rung_diameter_mm {
        Some(d) => runner.sim.world_with_rung_diameter(args.seed, d * 1e-3)?,
        None => runner.sim.world(args.seed)?,
    };
    let settings = WebSettings { heartbeat_timeout_s: args.heartbeat_timeout_s, ..Default::default() };
    let front = WebFront::start(args.web, settings)?;
    let stop = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, stop.clone()).context("installing the signal handlers")?;
    }
    let diameters: Vec<String> = world.rungs.iter().map(|r| format!("{:.1}", r.diameter_m * 1e3)).collect();
    println!(
        "rung assist: the simulated world of seed {} ({} rungs of {} mm), in process; open {}",
        args.seed,
        world.rungs.len(),
        diameters.join(", "),
        front.url()
    );
    use std::io::Write;
    std::io::stdout().flush().ok();
    let body = runner.sim.robot(&world, args.seed);
    let mut sim = SimWorld {
        runner: &runner,
        world,
        body,
        stepper: MotionStepper::new(),
        seed: args.seed,
        frames: 0,
        trace: None,
    };
    let result = serve(&mut sim, &front, args.fps, &stop);
    let m = front.metrics();
    println!(
        "rung assist: frame to display median {:.1} ms, p95 {:.1} ms over {} frames; click to first estimate median {:.0} ms over {} clicks; page frame rate median {:.1} fps",
        m.frame_to_display_ms.median,
        m.frame_to_display_ms.p95,
        m.frame_to_display_ms.count,
        m.click_to_estimate_ms.median,
        m.click_to_estimate_ms.count,
        m.page_fps.median
    );
    result
}

/// The loop: until `stop` is set.
fn serve(sim: &mut SimWorld, front: &WebFront, fps: f64, stop: &AtomicBool) -> anyhow::Result<()> {
    let runner: &TrialRunner = sim.runner;
    let stack = &runner.stack;
    let mut panel = AssistPanel::new(stack, Duration::from_millis(500));
    let mut mission: Option<Mission> = None;
    let mut message = String::from("click a rung on the image to measure it");
    let mut verdict: Option<Verdict> = None;
    let frame_period_s = 1.0 / fps;
    let mut next_frame_s = sim.body.clock_s;
    let mut status_sent = Instant::now() - Duration::from_secs(1);
    let started = Instant::now();
    while !stop.load(Ordering::Relaxed) {
        // Never ahead of the wall clock.
        let ahead = sim.body.clock_s - started.elapsed().as_secs_f64();
        if ahead > 0.0 {
            std::thread::sleep(Duration::from_secs_f64(ahead));
        }
        let mut commands: Vec<Command> = Vec::new();
        for request in front.take_requests() {
            match request {
                OperatorRequest::Click { u, v } => {
                    if sim.stepper.is_moving() {
                        message = "the robot moves: press Stop before pointing at another rung".into();
                        continue;
                    }
                    let mut m = Mission::new(stack, MissionMode::Assist);
                    m.handle(Event::Robot(sim.body.snapshot()));
                    commands.extend(m.handle(Event::Target(TargetChoice::Pixel(u, v))));
                    mission = Some(m);
                    verdict = None;
                    message = format!("measuring the rung at pixel ({u:.0}, {v:.0})");
                }
                OperatorRequest::Confirm => {
                    if let Some(m) = mission.as_mut() {
                        if m.awaiting_confirmation().is_some() {
                            message = "confirmed: the robot moves while the deadman is held".into();
                        }
                        commands.extend(m.handle(Event::Confirm));
                    }
                }
                OperatorRequest::Stop => {
                    sim.stepper.stop();
                    if let Some(m) = mission.as_mut() {
                        commands.extend(m.handle(Event::Cancel));
                    }
                    message = "stopped by the operator".into();
                }
            }
        }
        // The deadman: no permit, no motion, from this control period on.
        if sim.stepper.is_moving() {
            let permit = front.motion_permit();
            if !permit.is_granted() {
                sim.stepper.stop();
                if let Some(m) = mission.as_mut() {
                    commands.extend(m.handle(Event::Cancel));
                }
                message = format!("stopped: {permit}; the base has a zero twist and the arm's goal is cancelled");
                tracing::warn!("assist: {message}");
            }
        }
        if sim.stepper.step(&mut sim.body) == StepOutcome::Done {
            if let Some(m) = mission.as_mut() {
                m.handle(Event::Robot(sim.body.snapshot()));
                commands.extend(m.handle(Event::MotionDone));
            }
        }
        if sim.body.clock_s + 1e-9 >= next_frame_s {
            next_frame_s += frame_period_s;
            let frame = sim.frame()?;
            if let Some(m) = mission.as_mut() {
                m.handle(Event::Robot(sim.body.snapshot()));
                commands.extend(m.handle(Event::Frame(frame.clone())));
            }
            panel.on_frame(&frame, mission.as_ref());
            front.publish_frame(&frame, panel.overlay(&frame, mission.as_ref()));
        }
        for command in commands {
            if let Err(why) = sim.carry_out(command) {
                if let Some(m) = mission.as_mut() {
                    m.handle(Event::MotionFailed(why));
                }
            }
        }
        if let Some(Ending::Hooked) = mission.as_ref().and_then(|m| m.ending()) {
            if verdict.is_none() {
                let judged = sim.runner.sim.judge.judge(&sim.body.log, &sim.world);
                verdict = Some(match judged.failure {
                    None => Verdict { success: true, detail: "the claw holds the rung between the rails".into() },
                    Some(f) => Verdict { success: false, detail: format!("{}: {}", f.reason.name(), f.detail) },
                });
                tracing::info!("assist: the judge: {verdict:?}");
            }
        }
        if status_sent.elapsed() >= Duration::from_millis(100) {
            status_sent = Instant::now();
            let status = panel.status(
                mission.as_ref(),
                sim.stepper.progress(),
                &sim.body.base_odom,
                sim.stepper.twist(),
                &message,
                verdict.clone(),
            );
            front.publish_status(&status);
        }
    }
    Ok(())
}
