//! Client connections: the accept loop, the bound on how many are open, and the
//! timeouts that close a connection which sends no request head (a half-open client
//! holding a socket) or sits idle between requests.
//!
//! Each connection is served by hyper's HTTP/1.1 server and is, at any time, in one
//! of three phases:
//! - **reading a head**: a new connection from its accept, or a kept-alive one from
//!   the first byte of its next request, until the request's head is parsed. Closed
//!   when that takes longer than the header-read timeout.
//! - **serving**: from a request's head to the last byte of its answer handed to
//!   hyper. No timeout here but the request timeout of the middleware.
//! - **idle**: a kept-alive connection after an answer, until the first byte of the
//!   next request; every write of the answer's bytes counts as activity, so a slow
//!   reader of a large answer is not idle. Closed after the keep-alive timeout.
//!
//! hyper's own header-read timer would do for the first phase, but it also runs while
//! a kept-alive connection waits, which makes the idle timeout the header timeout;
//! the phases are therefore watched here, one small state per connection.
//!
//! At the connection limit the listener stops accepting: a new client waits in the
//! kernel's backlog until a connection closes, which the header-read timeout bounds
//! for half-open ones. Shutdown stops accepting, asks every connection to finish its
//! request in flight and close, and waits for them all (a half-open one is closed by
//! its timeout, so shutdown takes at most the longer timeout).

use super::metrics::Metrics;
use axum::body::Body;
use axum::extract::Request;
use axum::response::Response;
use axum::Router;
use http_body_util::BodyExt;
use hyper::body::Incoming;
use hyper_util::rt::TokioIo;
use std::convert::Infallible;
use std::future::Future;
use std::io;
use std::net::SocketAddr;
use std::pin::{pin, Pin};
use std::sync::{Arc, Mutex};
use std::task::{Context, Poll};
use std::time::Duration;
use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{watch, Notify, OwnedSemaphorePermit, Semaphore};
use tokio::time::Instant;

/// Descriptors the process keeps for itself beyond its connections (store, logs,
/// the runtime's own), when the open-file limit is checked against the connection limit.
const RESERVED_DESCRIPTORS: u64 = 256;
/// How long the accept loop waits after an error that is not one client's (such as
/// running out of descriptors) before it accepts again.
const ACCEPT_ERROR_PAUSE: Duration = Duration::from_secs(1);
/// The least time between two warnings that the connection limit is reached.
const SATURATION_WARNING_PERIOD: Duration = Duration::from_secs(10);

/// The bounds every connection is held to.
#[derive(Debug, Clone, Copy)]
pub struct ConnectionLimits {
    pub header_read_timeout: Duration,
    pub keep_alive_timeout: Duration,
    pub max_connections: usize,
}

/// What a connection is waiting for, when it is not being served.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Wait {
    Head,
    Idle,
}

impl Wait {
    fn as_str(self) -> &'static str {
        match self {
            Wait::Head => "request head not received in time",
            Wait::Idle => "kept-alive connection idle",
        }
    }
}

struct Phase {
    /// Requests being served (more than one only when a client pipelines).
    in_flight: usize,
    /// What the connection waits for while nothing is served.
    wait: Wait,
    /// Since when it has waited: the accept, the first byte of a head, or the last
    /// activity of an idle connection.
    since: Instant,
}

/// The phase of one connection, updated by its socket and its service.
struct Activity {
    phase: Mutex<Phase>,
    /// Woken when the connection's deadline may have moved earlier or gone.
    changed: Notify,
}

impl Activity {
    fn new() -> Self {
        Self {
            phase: Mutex::new(Phase {
                in_flight: 0,
                wait: Wait::Head,
                since: Instant::now(),
            }),
            changed: Notify::new(),
        }
    }

    fn phase(&self) -> std::sync::MutexGuard<'_, Phase> {
        // The state is a few plain fields, valid after any panic.
        self.phase.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Bytes came in: an idle connection starts reading a head.
    fn read(&self) {
        let mut p = self.phase();
        if p.in_flight == 0 && p.wait == Wait::Idle {
            p.wait = Wait::Head;
            p.since = Instant::now();
            drop(p);
            self.changed.notify_one();
        }
    }

    /// Bytes went out: an idle connection still writing its last answer is not idle.
    fn wrote(&self) {
        let mut p = self.phase();
        if p.in_flight == 0 && p.wait == Wait::Idle {
            p.since = Instant::now();
        }
    }

    fn request_started(&self) {
        self.phase().in_flight += 1;
        self.changed.notify_one();
    }

    fn request_finished(&self) {
        let mut p = self.phase();
        p.in_flight = p.in_flight.saturating_sub(1);
        if p.in_flight == 0 {
            p.wait = Wait::Idle;
            p.since = Instant::now();
        }
        drop(p);
        self.changed.notify_one();
    }

    /// When the connection is to be closed if nothing happens first, and why; none
    /// while a request is served.
    fn deadline(&self, limits: &ConnectionLimits) -> Option<(Instant, Wait)> {
        let p = self.phase();
        if p.in_flight > 0 {
            return None;
        }
        let timeout = match p.wait {
            Wait::Head => limits.header_read_timeout,
            Wait::Idle => limits.keep_alive_timeout,
        };
        Some((p.since + timeout, p.wait))
    }
}

/// A request in flight on its connection, from its head to its answer's last frame
/// (the guard travels with the answer's body, which hyper drops when it is sent).
struct InFlight(Arc<Activity>);

impl InFlight {
    fn start(activity: &Arc<Activity>) -> Self {
        activity.request_started();
        Self(Arc::clone(activity))
    }
}

impl Drop for InFlight {
    fn drop(&mut self) {
        self.0.request_finished();
    }
}

/// The socket, telling the connection's [`Activity`] when bytes move.
struct Watched {
    io: TcpStream,
    activity: Arc<Activity>,
}

impl Watched {
    /// Tells the activity that bytes went out, when some did.
    fn count_write(&self, polled: Poll<io::Result<usize>>) -> Poll<io::Result<usize>> {
        if matches!(polled, Poll::Ready(Ok(n)) if n > 0) {
            self.activity.wrote();
        }
        polled
    }
}

impl AsyncRead for Watched {
    fn poll_read(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<io::Result<()>> {
        let this = self.get_mut();
        let before = buf.filled().len();
        let polled = Pin::new(&mut this.io).poll_read(cx, buf);
        if matches!(polled, Poll::Ready(Ok(()))) && buf.filled().len() > before {
            this.activity.read();
        }
        polled
    }
}

impl AsyncWrite for Watched {
    fn poll_write(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<io::Result<usize>> {
        let this = self.get_mut();
        let polled = Pin::new(&mut this.io).poll_write(cx, buf);
        this.count_write(polled)
    }

    fn poll_write_vectored(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[io::IoSlice<'_>],
    ) -> Poll<io::Result<usize>> {
        let this = self.get_mut();
        let polled = Pin::new(&mut this.io).poll_write_vectored(cx, bufs);
        this.count_write(polled)
    }

    fn is_write_vectored(&self) -> bool {
        self.io.is_write_vectored()
    }

    fn poll_flush(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.get_mut().io).poll_flush(cx)
    }

    fn poll_shutdown(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.get_mut().io).poll_shutdown(cx)
    }
}

/// The address a request's connection came from, in the request's extensions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PeerAddr(pub SocketAddr);

/// The router as one connection's hyper service, marking each request in flight.
#[derive(Clone)]
struct Service {
    router: Router,
    activity: Arc<Activity>,
    peer: Option<SocketAddr>,
}

impl hyper::service::Service<hyper::Request<Incoming>> for Service {
    type Response = Response;
    type Error = Infallible;
    type Future = Pin<Box<dyn Future<Output = Result<Response, Infallible>> + Send>>;

    fn call(&self, req: hyper::Request<Incoming>) -> Self::Future {
        let guard = InFlight::start(&self.activity);
        let mut router = self.router.clone();
        let peer = self.peer;
        Box::pin(async move {
            let mut req: Request = req.map(Body::new);
            if let Some(peer) = peer {
                req.extensions_mut().insert(PeerAddr(peer));
            }
            let response = tower::Service::call(&mut router, req).await?;
            Ok(response.map(|body| {
                Body::new(body.map_frame(move |frame| {
                    let _in_flight = &guard;
                    frame
                }))
            }))
        })
    }
}

/// Serves one accepted connection until it closes, times out, or shutdown has it
/// finish; its slot of the connection limit is given back when it returns.
async fn connection(
    stream: TcpStream,
    router: Router,
    limits: ConnectionLimits,
    metrics: Arc<Metrics>,
    mut stop: watch::Receiver<bool>,
    _slot: OwnedSemaphorePermit,
) {
    let activity = Arc::new(Activity::new());
    let service = Service {
        router,
        activity: Arc::clone(&activity),
        peer: stream.peer_addr().ok(),
    };
    let io = TokioIo::new(Watched {
        io: stream,
        activity: Arc::clone(&activity),
    });
    let mut conn = pin!(hyper::server::conn::http1::Builder::new()
        // The timeouts are kept here (see the module doc), not by hyper's timer.
        .header_read_timeout(None)
        .serve_connection(io, service));
    let mut stopping = *stop.borrow();
    if stopping {
        conn.as_mut().graceful_shutdown();
    }
    metrics.connections_open.increment(1.0);
    loop {
        let deadline = activity.deadline(&limits);
        let changed = activity.changed.notified();
        tokio::select! {
            served = conn.as_mut() => {
                if let Err(e) = served {
                    tracing::debug!(error = %e, "connection ended with an error");
                }
                break;
            }
            () = changed => {}
            () = tokio::time::sleep_until(deadline.map_or_else(Instant::now, |d| d.0)),
                if deadline.is_some() =>
            {
                if let Some((at, wait)) = activity.deadline(&limits) {
                    if at <= Instant::now() {
                        metrics.connections_timed_out.increment(1);
                        tracing::debug!(reason = wait.as_str(), "connection closed");
                        break;
                    }
                }
            }
            _ = stop.changed(), if !stopping => {
                stopping = true;
                conn.as_mut().graceful_shutdown();
            }
        }
    }
    metrics.connections_open.decrement(1.0);
}

/// Errors of accepting that concern one client only; any other (such as too many
/// open files) pauses the accept loop.
fn is_connection_error(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::ConnectionRefused
            | io::ErrorKind::ConnectionAborted
            | io::ErrorKind::ConnectionReset
    )
}

/// Accepts and serves connections until `shutdown` completes, then stops accepting,
/// lets every connection finish the request it serves, and returns when all are closed.
pub async fn serve(
    listener: TcpListener,
    router: Router,
    limits: ConnectionLimits,
    metrics: Arc<Metrics>,
    shutdown: impl Future<Output = ()>,
) {
    let slots = Arc::new(Semaphore::new(limits.max_connections));
    let (stop_tx, stop_rx) = watch::channel(false);
    // Every connection holds a clone of `open_rx`; `open_tx.closed()` waits for them all.
    let (open_tx, open_rx) = watch::channel(());
    let mut shutdown = pin!(shutdown);
    let mut warned: Option<Instant> = None;
    loop {
        let slot = match Arc::clone(&slots).try_acquire_owned() {
            Ok(slot) => slot,
            Err(_) => {
                if warned.is_none_or(|t| t.elapsed() >= SATURATION_WARNING_PERIOD) {
                    warned = Some(Instant::now());
                    tracing::warn!(
                        max_connections = limits.max_connections,
                        "connection limit reached: new connections wait until one closes"
                    );
                }
                tokio::select! {
                    slot = Arc::clone(&slots).acquire_owned() => {
                        slot.expect("the connection semaphore is never closed")
                    }
                    () = &mut shutdown => break,
                }
            }
        };
        let stream = tokio::select! {
            accepted = listener.accept() => match accepted {
                Ok((stream, _)) => stream,
                Err(e) if is_connection_error(&e) => continue,
                Err(e) => {
                    tracing::error!(error = %e, "cannot accept a connection");
                    tokio::time::sleep(ACCEPT_ERROR_PAUSE).await;
                    continue;
                }
            },
            () = &mut shutdown => break,
        };
        // Answers are one write each; do not hold them back for more.
        let _ = stream.set_nodelay(true);
        let (router, metrics, stop, open) = (
            router.clone(),
            Arc::clone(&metrics),
            stop_rx.clone(),
            open_rx.clone(),
        );
        tokio::spawn(async move {
            connection(stream, router, limits, metrics, stop, slot).await;
            drop(open);
        });
    }
    drop(listener);
    stop_tx.send_replace(true);
    drop(open_rx);
    open_tx.closed().await;
}

/// Raises the soft limit of open files to the hard limit (each connection holds
/// one), and warns when even that is short of the connection limit. Returns the
/// soft limit in force.
pub fn raise_open_file_limit(max_connections: usize) -> Option<u64> {
    let limit = open_file_limit()?;
    let want = (max_connections as u64).saturating_add(RESERVED_DESCRIPTORS);
    if limit < want {
        tracing::warn!(
            open_file_limit = limit,
            max_connections,
            "the open-file limit is below the connection limit and the descriptors the \
             process needs besides; accepting fails with too many open files before the \
             limit (raise `ulimit -n`, LimitNOFILE in systemd)"
        );
    }
    Some(limit)
}

#[cfg(unix)]
fn open_file_limit() -> Option<u64> {
    let mut rl = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit and setrlimit read and write the one struct passed, which
    // lives on this stack frame.
    unsafe {
        if libc::getrlimit(libc::RLIMIT_NOFILE, &mut rl) != 0 {
            return None;
        }
        if rl.rlim_cur < rl.rlim_max {
            let raised = libc::rlimit {
                rlim_cur: rl.rlim_max,
                rlim_max: rl.rlim_max,
            };
            if libc::setrlimit(libc::RLIMIT_NOFILE, &raised) == 0 {
                rl.rlim_cur = rl.rlim_max;
            }
        }
    }
    Some(rl.rlim_cur)
}

#[cfg(not(unix))]
fn open_file_limit() -> Option<u64> {
    None
}
