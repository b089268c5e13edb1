//! Worker processes: each job `carcass serve` runs, it runs in a process of its own,
//! the binary itself as `carcass worker`, so that no job can take the server down
//! with it or hold memory the server cannot take back.
//!
//! # What passes between them
//! The server writes the job's input (its request as stored) to the worker's standard
//! input and closes it. The worker runs it ([`super::run::JobRun`], with no caches:
//! the request path's are in the server) and writes [`Message`]s to its standard
//! output, one JSON object a line: its progress (at most every [`PROGRESS_EVERY`]),
//! each solver stage's time, and last how it ended; a succeeded run's report JSON
//! follows its last line, to the end of the output. Nothing else: the store, the
//! job's lease, its cancel and its fences stay with the server's job runner, which
//! alone writes.
//!
//! # Confinement
//! Between fork and exec ([`confine`]) the worker
//! - asks for SIGKILL when the server's thread that started it dies
//!   (`PR_SET_PDEATHSIG`; a runtime worker thread, which lives as long as the
//!   server), so that a server killed with SIGKILL leaves no worker computing, and
//!   exits at once if the server died before it asked;
//! - is limited to an address space (`RLIMIT_AS`) of its job's memory bound plus the
//!   fixed overhead of the binary's own mappings: a job that would outgrow its bound
//!   fails its own allocation, and Rust aborts that process with "memory allocation
//!   of N bytes failed" on its standard error.
//!
//! # How a worker ends
//! [`Worker::next`] gives its messages, then its [`WorkerEnd`]: the run's end when
//! it wrote one and exited 0, otherwise a crash in words, from its exit status and
//! the tail of its standard error ("its worker was killed by signal 9 (SIGKILL)",
//! "its worker ran out of memory under the 512 MiB limit"). [`Worker::kill`] kills
//! it (a cancel, the lease's loss, the end of the shutdown's grace); the process is
//! reaped before its end is given.

use super::run::{JobEnd, JobRun, Reports, STAGES};
use crate::service::error::{ApiError, Problem};
use crate::service::store::{JobProgress, Outcome, StageTimings};
use carcass_core::progress::Control;
use serde::{Deserialize, Serialize};
use std::cell::RefCell;
use std::io::{Read as _, Write};
use std::os::unix::process::ExitStatusExt as _;
use std::path::Path;
use std::process::{ExitStatus, Stdio};
use std::time::{Duration, Instant};
use tokio::io::{AsyncBufReadExt as _, AsyncRead, AsyncReadExt as _, AsyncWriteExt as _};
use tokio::sync::{mpsc, oneshot};

/// The least time between two progress messages of a worker (the server persists
/// progress twice a second).
pub const PROGRESS_EVERY: Duration = Duration::from_millis(100);
/// Bytes of a worker's standard error kept for the reason of its crash.
const STDERR_TAIL: usize = 4096;
/// Characters of a worker's standard error quoted in the reason of its crash.
const QUOTED: usize = 300;

/// Arguments of `carcass worker`.
#[derive(Debug, clap::Args)]
pub struct WorkerArgs {
    /// The id of the job on standard input (shown by `ps`; the job is the input).
    #[arg(long)]
    pub job: Option<String>,
    /// The job budget, bytes, that a sweep's linear prepared contact is held to once
    /// its window is known (none: unbounded).
    #[arg(long, default_value_t = u64::MAX)]
    pub budget: u64,
}

/// What a worker is confined to.
#[derive(Debug, Clone, Copy)]
pub struct Limits {
    /// Bytes of address space it may map (`RLIMIT_AS`).
    pub address_space: u64,
    /// The job budget its run holds a sweep's prepared contacts to, bytes.
    pub budget: u64,
}

/// One line of a worker's output.
#[derive(Debug, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Message {
    /// The run's latest progress.
    Progress(JobProgress),
    /// A solver stage took `seconds`.
    Stage { stage: String, seconds: f64 },
    /// The run succeeded; its report JSON follows, to the end of the output.
    Succeeded { timings: StageTimings },
    /// The run failed, for `error`.
    Failed {
        error: Problem,
        timings: Option<StageTimings>,
    },
}

/// `carcass worker`: runs the job on standard input and reports on standard output.
pub fn work(args: WorkerArgs) -> anyhow::Result<()> {
    crate::service::heap::tune();
    let mut input = String::new();
    std::io::stdin().read_to_string(&mut input)?;
    let out = Pipe {
        out: RefCell::new(std::io::BufWriter::new(std::io::stdout().lock())),
        last_progress: RefCell::new(None),
    };
    let end = JobRun {
        caches: None,
        reports: &out,
        budget: args.budget,
    }
    .to_end(&input);
    let mut w = out.out.into_inner();
    match end {
        JobEnd::Done {
            report_json,
            timings,
        } => {
            line(&mut w, &Message::Succeeded { timings })?;
            w.write_all(report_json.as_bytes())?;
        }
        JobEnd::Failed { error, timings } => line(
            &mut w,
            &Message::Failed {
                error: error.problem(),
                timings,
            },
        )?,
        // Nothing here asks a run to stop: the server stops a worker by killing it.
        JobEnd::Stopped => line(
            &mut w,
            &Message::Failed {
                error: ApiError::internal("the worker's run stopped unasked").problem(),
                timings: None,
            },
        )?,
    }
    w.flush()?;
    Ok(())
}

fn line(w: &mut impl Write, m: &Message) -> std::io::Result<()> {
    serde_json::to_writer(&mut *w, m)?;
    w.write_all(b"\n")?;
    w.flush()
}

/// The worker's end of the pipe: its reports, as [`Message`]s.
struct Pipe<W: Write> {
    out: RefCell<W>,
    last_progress: RefCell<Option<Instant>>,
}

impl<W: Write> Pipe<W> {
    fn send(&self, m: &Message) {
        if line(&mut *self.out.borrow_mut(), m).is_err() {
            // The server closed the pipe: it is gone or killing this process.
            std::process::exit(2);
        }
    }
}

impl<W: Write> Reports for Pipe<W> {
    fn progress(&self, progress: JobProgress) {
        let now = Instant::now();
        let mut last = self.last_progress.borrow_mut();
        if last.is_some_and(|t| now - t < PROGRESS_EVERY) {
            return;
        }
        *last = Some(now);
        drop(last);
        self.send(&Message::Progress(progress));
    }

    fn stage(&self, stage: &'static str, seconds: f64) {
        self.send(&Message::Stage {
            stage: stage.to_owned(),
            seconds,
        });
    }

    fn build_report(&self, _stage: &str, _done: usize, _total: usize) -> Control {
        Control::Continue
    }

    fn should_stop(&self) -> bool {
        false
    }
}

/// What a worker said, as the server hears it.
#[derive(Debug)]
pub enum Event {
    Progress(JobProgress),
    /// Solver stage (one of [`STAGES`]) and its seconds.
    Stage(&'static str, f64),
    /// The worker is gone (reaped), and this is how it ended.
    End(WorkerEnd),
}

/// How a worker ended.
#[derive(Debug)]
pub enum WorkerEnd {
    /// It ended its run (succeeded or failed), as the store records it.
    Ended(Outcome),
    /// It did not end its run: killed, aborted, out of memory, or exited otherwise;
    /// the reason in words ("its worker was killed by signal 9 (SIGKILL)").
    Crashed(String),
}

/// The server's handle on a running worker.
pub struct Worker {
    events: mpsc::Receiver<Event>,
    kill: Option<oneshot::Sender<()>>,
    pid: Option<u32>,
}

impl Worker {
    /// Starts `program worker --job <job>` on `input`, confined to `limits`.
    pub fn spawn(
        program: &Path,
        job: &str,
        input: String,
        limits: Limits,
    ) -> std::io::Result<Self> {
        let Limits {
            address_space,
            budget,
        } = limits;
        let parent = std::process::id();
        let mut command = tokio::process::Command::new(program);
        command
            .args(["worker", "--job", job, "--budget", &budget.to_string()])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .kill_on_drop(true);
        // SAFETY: `confine` makes only async-signal-safe calls (prctl, getppid,
        // setrlimit) and allocates nothing, as code between fork and exec must.
        unsafe {
            command.pre_exec(move || confine(parent, address_space));
        }
        let mut child = command.spawn()?;
        let pid = child.id();
        let (stdin, stdout, stderr) = (
            child.stdin.take().expect("piped"),
            child.stdout.take().expect("piped"),
            child.stderr.take().expect("piped"),
        );
        let (tx, events) = mpsc::channel(64);
        let (kill, killed) = oneshot::channel();
        tokio::spawn(async move {
            let mut stdin = stdin;
            // A worker that dies before reading it all makes this fail: its end says why.
            let _ = stdin.write_all(input.as_bytes()).await;
        });
        tokio::spawn(supervise(child, stdout, stderr, tx, killed, address_space));
        Ok(Self {
            events,
            kill: Some(kill),
            pid,
        })
    }

    /// The worker's process id.
    pub fn pid(&self) -> Option<u32> {
        self.pid
    }

    /// The worker's next event; after [`Event::End`], none follows. Cancel-safe.
    pub async fn next(&mut self) -> Event {
        self.events.recv().await.unwrap_or_else(|| {
            Event::End(WorkerEnd::Crashed(
                "its worker's supervision ended unexpectedly".into(),
            ))
        })
    }

    /// Kills the worker (SIGKILL); its end follows from [`Worker::next`] once reaped.
    pub fn kill(&mut self) {
        if let Some(kill) = self.kill.take() {
            let _ = kill.send(());
        }
    }
}

/// Between fork and exec: die with the server, and stay within `address_space`.
fn confine(parent: u32, address_space: u64) -> std::io::Result<()> {
    // SAFETY: plain system calls on this process, with valid arguments.
    unsafe {
        if libc::prctl(
            libc::PR_SET_PDEATHSIG,
            libc::SIGKILL as libc::c_ulong,
            0 as libc::c_ulong,
            0 as libc::c_ulong,
            0 as libc::c_ulong,
        ) != 0
        {
            return Err(std::io::Error::last_os_error());
        }
        // The server died before the request above: nobody waits for this worker.
        if libc::getppid() as u32 != parent {
            return Err(std::io::Error::from_raw_os_error(libc::ESRCH));
        }
        let limit = libc::rlimit {
            rlim_cur: address_space as libc::rlim_t,
            rlim_max: address_space as libc::rlim_t,
        };
        if libc::setrlimit(libc::RLIMIT_AS, &limit) != 0 {
            return Err(std::io::Error::last_os_error());
        }
    }
    Ok(())
}

/// Reads a worker's messages and end, forwards them, and kills it when asked (or
/// when its handle is dropped).
async fn supervise(
    mut child: tokio::process::Child,
    stdout: tokio::process::ChildStdout,
    stderr: tokio::process::ChildStderr,
    events: mpsc::Sender<Event>,
    mut kill: oneshot::Receiver<()>,
    address_space: u64,
) {
    let tail = tokio::spawn(stderr_tail(stderr));
    let mut out = tokio::io::BufReader::new(stdout);
    let read = async {
        let mut buf = Vec::new();
        loop {
            buf.clear();
            if out.read_until(b'\n', &mut buf).await? == 0 {
                return Ok::<_, std::io::Error>(None);
            }
            match serde_json::from_slice::<Message>(&buf) {
                Ok(Message::Progress(p)) => {
                    let _ = events.send(Event::Progress(p)).await;
                }
                Ok(Message::Stage { stage, seconds }) => {
                    if let Some(stage) = STAGES.iter().find(|s| **s == stage) {
                        let _ = events.send(Event::Stage(stage, seconds)).await;
                    }
                }
                Ok(Message::Succeeded { timings }) => {
                    let mut report = String::new();
                    out.read_to_string(&mut report).await?;
                    return Ok(Some(WorkerEnd::Ended(Outcome::Succeeded {
                        report_json: report,
                        timings,
                    })));
                }
                Ok(Message::Failed { error, timings }) => {
                    return Ok(Some(WorkerEnd::Ended(Outcome::Failed { error, timings })))
                }
                Err(e) => {
                    return Ok(Some(WorkerEnd::Crashed(format!(
                        "its worker wrote what is not a message ({e})"
                    ))))
                }
            }
        }
    };
    let mut killed = false;
    let said = tokio::select! {
        said = read => said,
        _ = &mut kill => {
            killed = true;
            Ok(None)
        }
    };
    if killed || matches!(said, Ok(Some(WorkerEnd::Crashed(_)))) {
        let _ = child.start_kill();
    }
    let status = tokio::select! {
        status = child.wait() => status,
        _ = &mut kill, if !killed => {
            let _ = child.start_kill();
            child.wait().await
        }
    };
    let tail = tail.await.unwrap_or_default();
    // An end counts only from a worker that then exited of itself: one killed while
    // writing its report wrote part of it.
    let end = match (said, status) {
        (Ok(Some(WorkerEnd::Crashed(reason))), _) => WorkerEnd::Crashed(reason),
        (Ok(Some(end)), Ok(status)) if status.success() => end,
        (_, Ok(status)) => WorkerEnd::Crashed(crash_reason(status, &tail, address_space)),
        (_, Err(e)) => WorkerEnd::Crashed(format!("its worker could not be waited for: {e}")),
    };
    let _ = events.send(Event::End(end)).await;
}

/// The last [`STDERR_TAIL`] bytes a worker writes to its standard error, less its
/// backtraces' frames: with `RUST_BACKTRACE` set, a panic or a failed allocation is
/// followed by kilobytes of frames that would push its words out of the tail.
async fn stderr_tail(stderr: impl AsyncRead + Unpin) -> String {
    let mut stderr = tokio::io::BufReader::new(stderr);
    let mut tail = Vec::new();
    let mut line = Vec::new();
    loop {
        line.clear();
        match stderr.read_until(b'\n', &mut line).await {
            Ok(1..) => {}
            _ => break,
        }
        if is_backtrace_line(&String::from_utf8_lossy(&line)) {
            continue;
        }
        tail.extend_from_slice(&line);
        if tail.len() > STDERR_TAIL {
            tail.drain(..tail.len() - STDERR_TAIL);
        }
    }
    String::from_utf8_lossy(&tail).into_owned()
}

/// Whether `line` is part of a Rust backtrace: its heading, a frame (`  12: name`),
/// a frame's place (`at src/x.rs:1:2`) or the note on omitted frames.
fn is_backtrace_line(line: &str) -> bool {
    let line = line.trim();
    let frame = line
        .split_once(':')
        .is_some_and(|(n, _)| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()));
    line == "stack backtrace:"
        || line.starts_with("at ")
        || line.starts_with("note: Some details are omitted")
        || frame
}

/// A crash in words, from the worker's exit status and what it last wrote to its
/// standard error (its [`stderr_tail`], free of backtrace frames: what a failed
/// allocation says is its last words).
pub fn crash_reason(status: ExitStatus, stderr: &str, address_space: u64) -> String {
    // What Rust's allocation-failure handler writes before it aborts.
    let out_of_memory = stderr.contains("memory allocation of");
    let said: Vec<&str> = stderr
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with("note: "))
        .collect();
    let said = said.join(" ");
    let quote = match said.char_indices().rev().nth(QUOTED) {
        Some((at, _)) => format!(": ...{}", &said[at..]),
        None if said.is_empty() => String::new(),
        None => format!(": {said}"),
    };
    if out_of_memory {
        return format!(
            "its worker ran out of memory under the {} MiB limit{quote}",
            address_space >> 20
        );
    }
    match (status.signal(), status.code()) {
        (Some(signal), _) => {
            format!(
                "its worker was killed by signal {signal} ({}){quote}",
                signal_name(signal)
            )
        }
        (None, Some(0)) => format!("its worker exited without ending its run{quote}"),
        (None, Some(code)) => format!("its worker exited with status {code}{quote}"),
        (None, None) => format!("its worker ended with {status}{quote}"),
    }
}

fn signal_name(signal: i32) -> &'static str {
    match signal {
        libc::SIGHUP => "SIGHUP",
        libc::SIGINT => "SIGINT",
        libc::SIGQUIT => "SIGQUIT",
        libc::SIGILL => "SIGILL",
        libc::SIGTRAP => "SIGTRAP",
        libc::SIGABRT => "SIGABRT",
        libc::SIGBUS => "SIGBUS",
        libc::SIGFPE => "SIGFPE",
        libc::SIGKILL => "SIGKILL",
        libc::SIGSEGV => "SIGSEGV",
        libc::SIGPIPE => "SIGPIPE",
        libc::SIGTERM => "SIGTERM",
        libc::SIGXCPU => "SIGXCPU",
        libc::SIGXFSZ => "SIGXFSZ",
        _ => "a signal",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::process::ExitStatusExt;

    /// The reason of a crash as the server says it: from what `stderr_tail` keeps
    /// of the worker's standard error.
    fn said(status: ExitStatus, stderr: &str, address_space: u64) -> String {
        let tail = tokio::runtime::Builder::new_current_thread()
            .build()
            .unwrap()
            .block_on(stderr_tail(stderr.as_bytes()));
        crash_reason(status, &tail, address_space)
    }

    #[test]
    fn a_crash_is_said_from_its_status_and_its_last_words() {
        let mib = 512 << 20;
        let signalled = |s: i32| ExitStatus::from_raw(s);
        let exited = |c: i32| ExitStatus::from_raw(c << 8);
        assert_eq!(
            said(signalled(libc::SIGKILL), "", mib),
            "its worker was killed by signal 9 (SIGKILL)"
        );
        assert_eq!(
            said(
                signalled(libc::SIGABRT),
                "memory allocation of 1073741824 bytes failed\n",
                mib
            ),
            "its worker ran out of memory under the 512 MiB limit: \
             memory allocation of 1073741824 bytes failed"
        );
        // With RUST_BACKTRACE set, a backtrace follows the allocation's words.
        assert_eq!(
            said(
                signalled(libc::SIGABRT),
                "memory allocation of 64 bytes failed\nstack backtrace:\n   0: std::backtrace\n   1: main\n",
                mib
            ),
            "its worker ran out of memory under the 512 MiB limit: \
             memory allocation of 64 bytes failed"
        );
        assert_eq!(
            said(
                exited(101),
                "\nthread 'main' panicked at src/x.rs:1:1:\nboom\nnote: run with \
                 `RUST_BACKTRACE=1` environment variable to display a backtrace\n",
                mib
            ),
            "its worker exited with status 101: thread 'main' panicked at src/x.rs:1:1: boom"
        );
        // A long backtrace after the words (RUST_BACKTRACE set) is not what is said,
        // nor does it push the words out of the tail.
        let frames: String = (0..200)
            .map(|i| format!("  {i:2}: carcass::f{i}\n             at ./src/x.rs:{i}:5\n"))
            .collect();
        let stderr = format!(
            "memory allocation of 1073741824 bytes failed\nstack backtrace:\n{frames}\
             note: Some details are omitted, run with `RUST_BACKTRACE=full` for a verbose backtrace.\n"
        );
        assert!(stderr.len() > 2 * STDERR_TAIL);
        assert_eq!(
            said(signalled(libc::SIGABRT), &stderr, mib),
            "its worker ran out of memory under the 512 MiB limit: \
             memory allocation of 1073741824 bytes failed"
        );
        let long = "x".repeat(2 * QUOTED);
        let quoted = said(signalled(libc::SIGSEGV), &long, mib);
        assert!(
            quoted.starts_with("its worker was killed by signal 11 (SIGSEGV): ...")
                && quoted.len() < QUOTED + 60,
            "{quoted}"
        );
    }
}
