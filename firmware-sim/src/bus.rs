//! The std side of the simulator: a set of virtual servos served on a pseudo-terminal. A
//! thread reads what clients write to the pty, feeds core's incremental [`Receiver`],
//! hands each instruction to the servo model's dispatcher and writes the replies back,
//! after the wire time and faults the configuration asks for.
//!
//! The slave end of the pty stays open in the bus thread, so its `/dev/pts/N` path stays
//! valid between clients and the master never sees a hang-up; it disappears when the bus
//! stops.

use std::collections::VecDeque;
use std::io::{ErrorKind, Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use armature_core::dynamixel::control_table::{baud_code, Address, Model, Ticks, XM430_W350};
use armature_core::dynamixel::{
    self as dxl, FrameError, Instruction, InstructionPacket, Receiver, ServoId,
};
use serialport::{ClearBuffer, SerialPort, TTYPort};

use crate::fault::{Fault, FaultKind, FaultTarget, Garbling, Rng};
use crate::servo::dispatch::{self, Reply, Sink};
use crate::servo::{Micros, Servo};
use crate::SimError;

/// The receive buffer: the longest instruction frame the servos take.
const RX_CAPACITY: usize = 4096;
/// Scratch space for read replies (a whole control table per servo for fast reads).
const SCRATCH: usize = 16 * 1024;
/// The longest the bus thread blocks before looking at its stop flag.
const POLL: Duration = Duration::from_millis(10);
/// Entries kept in the log, each servo's goal list and the fault record: the most recent
/// ones, so a simulator left streaming for hours does not grow without bound.
pub const HISTORY: usize = 1 << 18;
/// Unread bytes in the pty above which nobody is reading: they are thrown away, as a UART
/// overruns, rather than block the bus thread when the buffer fills.
const STALE_INPUT: u32 = 2048;

/// One servo on the bus.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ServoConfig {
    /// Its ID at power-on.
    pub id: ServoId,
    /// Its model (one of core's `control_table::MODELS`).
    pub model: &'static Model,
}

/// What to simulate.
#[derive(Clone, Debug, PartialEq)]
pub struct BusConfig {
    /// The servos, each with its ID and model.
    pub servos: Vec<ServoConfig>,
    /// The bus's baud rate; every servo's Baud Rate (8) is set to match at power-on.
    pub baud: u32,
    /// Delay each response by its Return Delay Time plus its wire time at `baud`.
    pub wire_timing: bool,
    /// Faults to inject.
    pub faults: Vec<Fault>,
    /// Seed for the faults' random choices.
    pub seed: u64,
}

impl Default for BusConfig {
    /// One XM430-W350 with ID 1 at 1 Mbps, no wire timing, no faults.
    fn default() -> Self {
        BusConfig {
            servos: vec![ServoConfig {
                id: ServoId::FACTORY,
                model: &XM430_W350,
            }],
            baud: 1_000_000,
            wire_timing: false,
            faults: Vec::new(),
            seed: 0,
        }
    }
}

impl BusConfig {
    /// Servos of one model with these IDs, at 1 Mbps, no wire timing, no faults.
    pub fn new(ids: &[u8], model: &'static Model) -> Result<BusConfig, SimError> {
        let servos = ids
            .iter()
            .map(|&n| {
                ServoId::new(n)
                    .filter(|id| !id.is_broadcast())
                    .map(|id| ServoConfig { id, model })
                    .ok_or(SimError::InvalidId(n))
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(BusConfig {
            servos,
            ..BusConfig::default()
        })
    }

    /// Adds a servo.
    pub fn with_servo(mut self, id: ServoId, model: &'static Model) -> BusConfig {
        self.servos.push(ServoConfig { id, model });
        self
    }

    /// Sets the baud rate.
    pub fn with_baud(mut self, baud: u32) -> BusConfig {
        self.baud = baud;
        self
    }

    /// Turns wire timing on or off.
    pub fn with_wire_timing(mut self, on: bool) -> BusConfig {
        self.wire_timing = on;
        self
    }

    /// Adds a fault.
    pub fn with_fault(mut self, fault: Fault) -> BusConfig {
        self.faults.push(fault);
        self
    }

    /// Sets the fault seed.
    pub fn with_seed(mut self, seed: u64) -> BusConfig {
        self.seed = seed;
        self
    }

    /// Checks that the bus can be built: at least one servo, IDs valid and distinct, a baud
    /// rate every model supports, faults aimed at servos that exist.
    pub fn validate(&self) -> Result<(), SimError> {
        self.checked_baud_code().map(|_| ())
    }

    /// Checks the configuration; returns the Baud Rate code of `baud`.
    fn checked_baud_code(&self) -> Result<u8, SimError> {
        if self.servos.is_empty() {
            return Err(SimError::NoServos);
        }
        let mut seen = [false; 256];
        for s in &self.servos {
            if s.id.is_broadcast() {
                return Err(SimError::InvalidId(s.id.get()));
            }
            let slot = seen.get_mut(usize::from(s.id.get()));
            match slot {
                Some(true) => return Err(SimError::DuplicateId(s.id.get())),
                Some(slot) => *slot = true,
                None => return Err(SimError::InvalidId(s.id.get())),
            }
        }
        let code = baud_code(self.baud);
        for s in &self.servos {
            let supported = code.is_some_and(|c| {
                s.model
                    .item(dxl::control_table::BAUD_RATE)
                    .is_some_and(|item| item.in_range(i64::from(c), |_| None))
            });
            if !supported {
                return Err(SimError::UnsupportedBaud {
                    baud: self.baud,
                    model: s.model.name,
                });
            }
        }
        for f in &self.faults {
            if let FaultTarget::Servo(id) = f.target {
                if !self.servos.iter().any(|s| s.id == id) {
                    return Err(SimError::BadFault {
                        spec: f.to_string(),
                        reason: format!("there is no servo {id} on the bus"),
                    });
                }
            }
        }
        code.ok_or(SimError::UnsupportedBaud {
            baud: self.baud,
            model: "bus",
        })
    }
}

/// Where the servos' time comes from: motion and log timestamps follow it.
pub trait Clock: Send + Sync {
    /// Time since the clock's epoch.
    fn now(&self) -> Duration;
}

/// Real time since the clock was made.
#[derive(Clone, Copy, Debug)]
pub struct SystemClock(Instant);

impl SystemClock {
    /// A clock starting now.
    pub fn new() -> SystemClock {
        SystemClock(Instant::now())
    }
}

impl Default for SystemClock {
    fn default() -> Self {
        SystemClock::new()
    }
}

impl Clock for SystemClock {
    fn now(&self) -> Duration {
        self.0.elapsed()
    }
}

/// A clock that moves only when told: motion tests without waiting.
#[derive(Debug, Default)]
pub struct ManualClock(AtomicU64);

impl ManualClock {
    /// A clock at zero.
    pub fn new() -> ManualClock {
        ManualClock(AtomicU64::new(0))
    }

    /// Moves the clock forward.
    pub fn advance(&self, by: Duration) {
        let nanos = u64::try_from(by.as_nanos()).unwrap_or(u64::MAX);
        self.0.fetch_add(nanos, Ordering::SeqCst);
    }
}

impl Clock for ManualClock {
    fn now(&self) -> Duration {
        Duration::from_nanos(self.0.load(Ordering::SeqCst))
    }
}

/// One instruction frame the bus received.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LoggedInstruction {
    /// When, by the bus's clock, since it started.
    pub at: Duration,
    /// The instruction.
    pub instruction: Instruction,
    /// The ID it was sent to (broadcast for sync and bulk instructions).
    pub id: ServoId,
    /// Its parameters, unstuffed.
    pub params: Vec<u8>,
}

/// One fault that struck.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaultEvent {
    /// When, by the bus's clock, since it started.
    pub at: Duration,
    /// The servo it struck (by its ID at the time).
    pub servo: ServoId,
    /// What happened.
    pub kind: FaultKind,
    /// What it did to the response's bytes (corrupt, truncate, junk, garble); `None` for
    /// the other kinds.
    pub garbling: Option<Garbling>,
}

/// What the bus thread and the API share.
struct Shared {
    servos: Vec<Servo>,
    goals: Vec<History<i32>>,
    log: History<LoggedInstruction>,
    faults: History<FaultEvent>,
}

/// The most recent [`HISTORY`] entries of something.
struct History<T>(VecDeque<T>);

impl<T: Clone> History<T> {
    fn new() -> History<T> {
        History(VecDeque::new())
    }

    fn push(&mut self, item: T) {
        if self.0.len() >= HISTORY {
            self.0.pop_front();
        }
        self.0.push_back(item);
    }

    fn extend(&mut self, items: impl IntoIterator<Item = T>) {
        for item in items {
            self.push(item);
        }
    }

    fn to_vec(&self) -> Vec<T> {
        self.0.iter().cloned().collect()
    }
}

/// Virtual servos on a pseudo-terminal, served until [`VirtualBus::stop`] or drop.
pub struct VirtualBus {
    path: PathBuf,
    shared: Arc<Mutex<Shared>>,
    clock: Arc<dyn Clock>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl std::fmt::Debug for VirtualBus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VirtualBus")
            .field("path", &self.path)
            .field("running", &self.thread.is_some())
            .finish_non_exhaustive()
    }
}

fn micros(d: Duration) -> Micros {
    Micros(u64::try_from(d.as_micros()).unwrap_or(u64::MAX))
}

fn lock(shared: &Mutex<Shared>) -> MutexGuard<'_, Shared> {
    // A poisoned lock only means a panic elsewhere; the data is still the best there is.
    shared.lock().unwrap_or_else(|e| e.into_inner())
}

impl VirtualBus {
    /// Creates the servos and the pty, and starts serving, on real time.
    pub fn start(config: BusConfig) -> Result<VirtualBus, SimError> {
        VirtualBus::start_with_clock(config, Arc::new(SystemClock::new()))
    }

    /// Like [`VirtualBus::start`], with time (motion, log) from `clock`.
    pub fn start_with_clock(
        config: BusConfig,
        clock: Arc<dyn Clock>,
    ) -> Result<VirtualBus, SimError> {
        let code = config.checked_baud_code()?;
        let now = micros(clock.now());
        let servos: Vec<Servo> = config
            .servos
            .iter()
            .map(|s| Servo::new(s.model, s.id, code, now))
            .collect();
        let (master, slave) = TTYPort::pair()?;
        let path = PathBuf::from(slave.name().ok_or(SimError::NoPtyPath)?);
        let shared = Arc::new(Mutex::new(Shared {
            goals: (0..servos.len()).map(|_| History::new()).collect(),
            servos,
            log: History::new(),
            faults: History::new(),
        }));
        let stop = Arc::new(AtomicBool::new(false));
        let mut server = Server {
            master,
            slave,
            shared: Arc::clone(&shared),
            clock: Arc::clone(&clock),
            stop: Arc::clone(&stop),
            baud: config.baud,
            baud_code: code,
            wire_timing: config.wire_timing,
            faults: FaultState::new(&config),
            rx: Box::new(Receiver::new()),
            mirror: Vec::new(),
            out: VecDeque::new(),
            cursor: Instant::now(),
            scratch: vec![0; SCRATCH],
        };
        server.start_faults();
        let thread = std::thread::Builder::new()
            .name("armature-sim-bus".into())
            .spawn(move || server.run())?;
        Ok(VirtualBus {
            path,
            shared,
            clock,
            stop,
            thread: Some(thread),
        })
    }

    /// The pty's path (`/dev/pts/N`): open it as a serial port at any baud rate.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The servos' IDs now (an ID write or factory reset changes them), in config order.
    pub fn servo_ids(&self) -> Vec<ServoId> {
        lock(&self.shared).servos.iter().map(Servo::id).collect()
    }

    fn now(&self) -> Micros {
        micros(self.clock.now())
    }

    fn with_servo<T>(&self, id: ServoId, f: impl FnOnce(&mut Servo, usize) -> T) -> Option<T> {
        let mut shared = lock(&self.shared);
        let index = shared.servos.iter().position(|s| s.id() == id)?;
        shared.servos.get_mut(index).map(|s| f(s, index))
    }

    /// A copy of the servo's control table, motion brought up to now.
    pub fn control_table(&self, id: ServoId) -> Option<Vec<u8>> {
        let now = self.now();
        self.with_servo(id, |s, _| s.image(now).to_vec())
    }

    /// The value of the item at `address` (signed items sign-extended), up to now.
    pub fn read_item(&self, id: ServoId, address: Address) -> Option<i64> {
        let now = self.now();
        self.with_servo(id, |s, _| s.item_value(now, address))
            .flatten()
    }

    /// Every instruction frame received so far, in order (the most recent [`HISTORY`]).
    pub fn log(&self) -> Vec<LoggedInstruction> {
        lock(&self.shared).log.to_vec()
    }

    /// Every fault that has struck so far, in order: what the client should have seen
    /// go wrong, whatever its timing.
    pub fn fault_events(&self) -> Vec<FaultEvent> {
        lock(&self.shared).faults.to_vec()
    }

    /// Every Goal Position the servo accepted, in order (write, action after reg write,
    /// sync write, bulk write; the most recent [`HISTORY`]).
    pub fn goal_positions(&self, id: ServoId) -> Vec<i32> {
        let shared = lock(&self.shared);
        shared
            .servos
            .iter()
            .position(|s| s.id() == id)
            .and_then(|i| shared.goals.get(i).map(History::to_vec))
            .unwrap_or_default()
    }

    /// Puts the shaft where Present Position reads `position` (false if no such servo).
    pub fn set_present_position(&self, id: ServoId, position: Ticks) -> bool {
        let now = self.now();
        self.with_servo(id, |s, _| s.set_present_position(now, position))
            .is_some()
    }

    /// Stops serving; the pty's path disappears. Also done on drop.
    pub fn stop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

impl Drop for VirtualBus {
    fn drop(&mut self) {
        self.stop();
    }
}

/// Per-servo counts and the state of each fault.
struct FaultState {
    faults: Vec<Fault>,
    /// Instructions each servo has received (by config index).
    received: Vec<u32>,
    /// How often each per-response fault has struck.
    strikes: Vec<u32>,
    /// Whether each state fault has struck each servo.
    struck: Vec<Vec<bool>>,
    rng: Rng,
}

impl FaultState {
    fn new(config: &BusConfig) -> FaultState {
        let n = config.servos.len();
        FaultState {
            faults: config.faults.clone(),
            received: vec![0; n],
            strikes: vec![0; config.faults.len()],
            struck: vec![vec![false; n]; config.faults.len()],
            rng: Rng::new(config.seed),
        }
    }
}

/// A reply made by the dispatcher, owned so it outlives the lock.
struct OwnedReply {
    id: ServoId,
    servo: usize,
    error: dxl::ErrorField,
    params: Vec<u8>,
    return_delay_us: u32,
}

#[derive(Default)]
struct Collect {
    replies: Vec<OwnedReply>,
    goals: Vec<(usize, Ticks)>,
}

impl Sink for Collect {
    fn reply(&mut self, reply: Reply<'_>) {
        self.replies.push(OwnedReply {
            id: reply.id,
            servo: reply.servo,
            error: reply.error,
            params: reply.params.to_vec(),
            return_delay_us: reply.return_delay_us,
        });
    }

    fn goal_accepted(&mut self, servo: usize, goal: Ticks) {
        self.goals.push((servo, goal));
    }
}

/// A frame waiting for its time on the wire.
struct Pending {
    due: Instant,
    bytes: Vec<u8>,
}

/// The bus thread's state.
struct Server {
    master: TTYPort,
    slave: TTYPort,
    shared: Arc<Mutex<Shared>>,
    clock: Arc<dyn Clock>,
    stop: Arc<AtomicBool>,
    baud: u32,
    baud_code: u8,
    wire_timing: bool,
    faults: FaultState,
    rx: Box<Receiver<RX_CAPACITY>>,
    /// The bytes the receiver holds, mirrored: its CRC error says nothing of the bad
    /// frame's ID, which a CRC-error status needs, so it is read from here.
    mirror: Vec<u8>,
    out: VecDeque<Pending>,
    /// When the last queued reply finishes on the wire.
    cursor: Instant,
    scratch: Vec<u8>,
}

impl Server {
    fn run(mut self) {
        let mut buf = [0u8; 1024];
        let mut last_rx = Instant::now();
        // Silence of this long ends a frame in progress when another frame is buffered behind
        // it: a few bytes' time, and at least 20 ms, because a client's writes reach a pty in
        // pieces with gaps a real wire never has (QEMU's UART under load pauses for
        // milliseconds mid-frame). It stays under dynamixel2's 34 ms reply timeout, so a
        // frame hidden behind a cut-off one is answered in time.
        let idle =
            Duration::from_micros((20 * 10 * 1_000_000 / u64::from(self.baud.max(1))).max(20_000));
        // A frame in progress with nothing behind it is held, not cut off, at the limit: on a
        // busy machine the kernel can hand one write to the master in two pieces more than
        // 20 ms apart, and cutting it then loses a good frame. It is cut off when the next
        // bytes begin with a header (the client has moved on to a new frame).
        let mut held = false;
        while !self.stop.load(Ordering::SeqCst) {
            let now = Instant::now();
            while self.out.front().is_some_and(|p| p.due <= now) {
                if let Some(p) = self.out.pop_front() {
                    self.send(&p.bytes);
                }
            }
            let mut wait = POLL;
            if let Some(p) = self.out.front() {
                wait = wait.min(p.due.saturating_duration_since(now));
            }
            if self.rx.buffered() > 0 && !held {
                wait = wait.min((last_rx + idle).saturating_duration_since(now));
            }
            let _ = self.master.set_timeout(wait);
            match self.master.read(&mut buf) {
                Ok(n) if n > 0 => {
                    last_rx = Instant::now();
                    let bytes = buf.get(..n).unwrap_or(&[]);
                    if held && bytes.starts_with(&dxl::HEADER) {
                        self.rx.line_idle();
                        self.process();
                    }
                    held = false;
                    self.feed(bytes);
                }
                Ok(_) => {}
                Err(e) if e.kind() == ErrorKind::TimedOut || e.kind() == ErrorKind::Interrupted => {
                }
                // Nothing sensible to do about other errors but not spin on them.
                Err(_) => std::thread::sleep(Duration::from_millis(1)),
            }
            if self.rx.buffered() > 0 && !held && last_rx.elapsed() >= idle {
                if self.frame_behind_first() {
                    self.rx.line_idle();
                    self.process();
                } else {
                    held = true;
                }
            }
        }
    }

    /// Whether a whole header follows the start of the frame in progress. After
    /// [`Server::process`] the mirror holds exactly the receiver's unconsumed bytes.
    fn frame_behind_first(&self) -> bool {
        self.mirror
            .get(1..)
            .is_some_and(|rest| rest.windows(dxl::HEADER.len()).any(|w| w == dxl::HEADER))
    }

    /// Writes a frame to the clients, throwing away what nobody has read.
    fn send(&mut self, bytes: &[u8]) {
        if self.slave.bytes_to_read().is_ok_and(|n| n > STALE_INPUT) {
            let _ = self.slave.clear(ClearBuffer::Input);
        }
        let _ = self.master.set_timeout(Duration::from_millis(50));
        let _ = self.master.write_all(bytes);
    }

    fn feed(&mut self, mut bytes: &[u8]) {
        while !bytes.is_empty() {
            let n = self.rx.push(bytes);
            let (taken, rest) = bytes.split_at(n.min(bytes.len()));
            self.mirror.extend_from_slice(taken);
            bytes = rest;
            self.process();
            if n == 0 && self.rx.buffered() >= RX_CAPACITY {
                // Cannot happen with core's receiver (it drops what cannot be a frame),
                // but a full buffer must never stall the bus.
                self.rx.clear();
                self.mirror.clear();
            }
        }
    }

    fn process(&mut self) {
        loop {
            let item = match self.rx.next_frame() {
                None => break,
                Some(Ok(frame)) => Ok((frame.id, frame.instruction, frame.body.to_vec())),
                Some(Err(e)) => Err(e),
            };
            match item {
                Ok((id, code, body)) => self.frame(id, code, &body),
                Err(FrameError::BadCrc { .. }) => {
                    // The receiver has skipped the bad frame's first byte.
                    let start = self
                        .mirror
                        .len()
                        .saturating_sub(self.rx.buffered())
                        .saturating_sub(1);
                    let id = self.mirror.get(start + 4).copied();
                    let code = self.mirror.get(start + 7).copied();
                    if let (Some(id), Some(code)) = (id, code) {
                        self.bad_crc(id, code);
                    }
                }
                // Garbage, cut-off and oversized frames get no answer on a real bus either.
                Err(_) => {}
            }
        }
        let keep = self.rx.buffered().min(self.mirror.len());
        let drop = self.mirror.len() - keep;
        self.mirror.drain(..drop);
    }

    fn bad_crc(&mut self, id: u8, code: u8) {
        let mut sink = Collect::default();
        {
            let mut shared = lock(&self.shared);
            dispatch::Bus {
                servos: &mut shared.servos,
                baud_code: self.baud_code,
            }
            .bad_crc(id, code, &mut sink);
        }
        self.emit(sink);
    }

    fn frame(&mut self, id: ServoId, code: u8, body: &[u8]) {
        let now = micros(self.clock.now());
        let Some(instruction) = Instruction::from_code(code) else {
            let mut sink = Collect::default();
            {
                let mut shared = lock(&self.shared);
                dispatch::Bus {
                    servos: &mut shared.servos,
                    baud_code: self.baud_code,
                }
                .unknown_instruction(id, &mut sink);
            }
            self.emit(sink);
            return;
        };
        // A status from some other device on the line is none of the servos' business.
        if instruction == Instruction::Status {
            return;
        }
        let packet = InstructionPacket {
            id,
            instruction,
            params: body,
        };
        let mut sink = Collect::default();
        {
            let mut guard = lock(&self.shared);
            let shared = &mut *guard;
            shared.log.push(LoggedInstruction {
                at: Duration::from_micros(now.0),
                instruction,
                id,
                params: body.to_vec(),
            });
            let involved: Vec<usize> = (0..shared.servos.len())
                .filter(|&i| {
                    shared
                        .servos
                        .get(i)
                        .is_some_and(|s| s.is_online() && dispatch::involves(&packet, s))
                })
                .collect();
            for &i in &involved {
                if let Some(c) = self.faults.received.get_mut(i) {
                    *c = c.saturating_add(1);
                }
            }
            dispatch::Bus {
                servos: &mut shared.servos,
                baud_code: self.baud_code,
            }
            .instruction(&packet, now, &mut self.scratch, &mut sink);
            for &(i, goal) in &sink.goals {
                if let Some(g) = shared.goals.get_mut(i) {
                    g.push(goal.0);
                }
            }
            let events = strike_state_faults(&mut self.faults, &mut shared.servos, &involved, now);
            shared.faults.extend(events);
        }
        self.emit(sink);
    }

    /// Arms the faults that strike before any instruction (`after=0`).
    fn start_faults(&mut self) {
        let now = micros(self.clock.now());
        let mut shared = lock(&self.shared);
        let all: Vec<usize> = (0..shared.servos.len()).collect();
        let events = strike_state_faults(&mut self.faults, &mut shared.servos, &all, now);
        shared.faults.extend(events);
    }

    /// Encodes replies, applies per-response faults and queues them for the wire.
    fn emit(&mut self, sink: Collect) {
        for reply in sink.replies {
            let mut frame = vec![0u8; reply.params.len() * 2 + 16];
            let Ok(n) = dxl::encode_status(&mut frame, reply.id, reply.error, &reply.params) else {
                continue;
            };
            frame.truncate(n);
            let servo_id = {
                let shared = lock(&self.shared);
                shared.servos.get(reply.servo).map(Servo::id)
            };
            let mut struck = Vec::new();
            let mut late = Duration::ZERO;
            let mut dropped = false;
            let mut junk = Vec::new();
            if let Some(servo_id) = servo_id {
                let received = self.faults.received.get(reply.servo).copied().unwrap_or(0);
                for (k, fault) in self.faults.faults.iter().enumerate() {
                    if !fault.kind.is_per_response()
                        || !fault.target.hits(servo_id)
                        || received <= fault.after
                    {
                        continue;
                    }
                    let Some(strikes) = self.faults.strikes.get_mut(k) else {
                        continue;
                    };
                    if fault.count.is_some_and(|n| *strikes >= n)
                        || !self.faults.rng.chance(fault.probability)
                    {
                        continue;
                    }
                    *strikes += 1;
                    // Faults that strike the same response act in config order, each on the
                    // bytes the one before left.
                    let garbling = Garbling::draw(fault.kind, frame.len(), &mut self.faults.rng);
                    if let Some(g) = &garbling {
                        g.apply(&mut frame, &mut junk);
                    }
                    struck.push(FaultEvent {
                        at: self.clock.now(),
                        servo: servo_id,
                        kind: fault.kind,
                        garbling,
                    });
                    match fault.kind {
                        FaultKind::Drop => dropped = true,
                        FaultKind::Delay(d) => late += d,
                        FaultKind::Corrupt
                        | FaultKind::Truncate
                        | FaultKind::Junk
                        | FaultKind::Garble
                        | FaultKind::Silent
                        | FaultKind::Hardware(_) => {}
                    }
                }
            }
            if !struck.is_empty() {
                lock(&self.shared).faults.extend(struck);
            }
            // A dropped response takes its junk with it: nothing at all goes out.
            if dropped {
                continue;
            }
            if !junk.is_empty() {
                junk.extend_from_slice(&frame);
                frame = junk;
            }
            let now = Instant::now();
            let start = self.cursor.max(now);
            let mut due = start + late;
            if self.wire_timing {
                let bits = frame.len() as u64 * 10;
                let wire = Duration::from_nanos(bits * 1_000_000_000 / u64::from(self.baud.max(1)));
                due += Duration::from_micros(u64::from(reply.return_delay_us)) + wire;
            }
            self.cursor = due;
            self.out.push_back(Pending { due, bytes: frame });
        }
    }
}

/// Silent servos and hardware errors: each strikes a servo once, right after the servo's
/// `after`-th instruction (or at start for `after=0`), with its probability each time.
fn strike_state_faults(
    faults: &mut FaultState,
    servos: &mut [Servo],
    involved: &[usize],
    now: Micros,
) -> Vec<FaultEvent> {
    let mut events = Vec::new();
    for (k, fault) in faults.faults.iter().enumerate() {
        if fault.kind.is_per_response() {
            continue;
        }
        for &i in involved {
            let Some(servo) = servos.get_mut(i) else {
                continue;
            };
            let received = faults.received.get(i).copied().unwrap_or(0);
            let Some(struck) = faults.struck.get_mut(k).and_then(|v| v.get_mut(i)) else {
                continue;
            };
            if *struck || !fault.target.hits(servo.id()) || received < fault.after {
                continue;
            }
            if !faults.rng.chance(fault.probability) {
                continue;
            }
            *struck = true;
            events.push(FaultEvent {
                at: Duration::from_micros(now.0),
                servo: servo.id(),
                kind: fault.kind,
                garbling: None,
            });
            match fault.kind {
                FaultKind::Silent => servo.set_online(false),
                FaultKind::Hardware(e) => servo.raise_hardware_error(now, e),
                _ => {}
            }
        }
    }
    events
}
