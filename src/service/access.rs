//! Access control: optional API keys (bearer tokens) with scopes, a rate limit per
//! key, and an audit line for every write.
//!
//! A key is created by `carcass keys create`, which prints its token once; the store
//! keeps only the token's SHA-256 (a token is 256 random bits, so a plain hash, not
//! a slow one, is what stands between a leaked table and a working token). Scopes:
//! `read` (every GET, and the inflation and axle-force solves by POST), `submit`
//! (registering tires, submitting and cancelling jobs), `admin` (deleting tires,
//! `/metrics`, and every other scope). A key sees the jobs it submitted, an admin
//! key every job; tires are shared (a tire's id is its content). The probes
//! (`/healthz`, `/readyz`) and `/openapi.yaml` need no key.
//!
//! Keys are off unless `--api-keys` is given; a bind address that is not loopback
//! then needs `--insecure-no-auth`, so that a service reachable from elsewhere
//! never runs open by accident. With keys on, the keys in force are re-read from the
//! store every second, so a key created or revoked by the command (on any replica's
//! store) counts within about a second.

use super::connections::PeerAddr;
use super::error::ApiError;
use super::store::{KeyRecord, KeyStore};
use super::AppState;
use axum::extract::{FromRequestParts, MatchedPath, Request, State};
use axum::http::request::Parts;
use axum::http::{header, HeaderValue, Method};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use sha2::{Digest, Sha256};
use std::collections::HashMap;
use std::sync::{Arc, Mutex, RwLock};
use std::time::{Duration, Instant};

/// What a key may do.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Scope {
    Read,
    Submit,
    Admin,
}

impl Scope {
    pub const ALL: [Scope; 3] = [Scope::Read, Scope::Submit, Scope::Admin];

    pub fn as_str(self) -> &'static str {
        match self {
            Scope::Read => "read",
            Scope::Submit => "submit",
            Scope::Admin => "admin",
        }
    }

    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|x| x.as_str() == s)
    }
}

/// Scopes from their names, comma-separated (`read,submit`): at least one, each known.
pub fn parse_scopes(s: &str) -> Result<Vec<Scope>, String> {
    let mut scopes = Vec::new();
    for name in s.split(',').map(str::trim).filter(|n| !n.is_empty()) {
        let scope = Scope::parse(&name.to_ascii_lowercase()).ok_or_else(|| {
            format!("unknown scope '{name}': the scopes are read, submit and admin")
        })?;
        if !scopes.contains(&scope) {
            scopes.push(scope);
        }
    }
    if scopes.is_empty() {
        return Err("name at least one scope: read, submit or admin".into());
    }
    scopes.sort();
    Ok(scopes)
}

/// Scopes as stored and shown: `read,submit`.
pub fn scopes_text(scopes: &[Scope]) -> String {
    scopes
        .iter()
        .map(|s| s.as_str())
        .collect::<Vec<_>>()
        .join(",")
}

/// The SHA-256 of a token, in hex: what the store keeps.
pub fn token_hash(token: &str) -> String {
    hex(&Sha256::digest(token.as_bytes()))
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn random_hex(n: usize) -> anyhow::Result<String> {
    let mut bytes = vec![0u8; n];
    getrandom::fill(&mut bytes)
        .map_err(|e| anyhow::anyhow!("no randomness from the operating system: {e}"))?;
    Ok(hex(&bytes))
}

/// A new key: its record for the store and its token, shown once.
pub struct NewKey {
    pub record: KeyRecord,
    pub token: String,
}

/// The prefix of every token, so that a leaked one is recognisable (secret scanners).
pub const TOKEN_PREFIX: &str = "carcass_";

/// A new key with `scopes`: a 12-digit hex id and a token of 256 random bits.
pub fn new_key(scopes: Vec<Scope>, name: Option<String>, now_ms: i64) -> anyhow::Result<NewKey> {
    let token = format!("{TOKEN_PREFIX}{}", random_hex(32)?);
    Ok(NewKey {
        record: KeyRecord {
            id: random_hex(6)?,
            hash: token_hash(&token),
            scopes: scopes_text(&scopes),
            name,
            created_ms: now_ms,
            revoked_ms: None,
        },
        token,
    })
}

/// A key in force, as the server holds it.
#[derive(Debug)]
pub struct Key {
    pub id: String,
    pub scopes: Vec<Scope>,
}

impl Key {
    fn has(&self, scope: Scope) -> bool {
        self.scopes.contains(&Scope::Admin) || self.scopes.contains(&scope)
    }
}

/// Who is asking: a key, or anyone (keys off).
#[derive(Debug, Clone)]
pub struct Caller(Option<Arc<Key>>);

impl Caller {
    /// The key's id; none when keys are off.
    pub fn key_id(&self) -> Option<&str> {
        self.0.as_ref().map(|k| k.id.as_str())
    }

    /// Whether the caller sees the job submitted by `submitted_by`: its own, or any
    /// for an admin key or with keys off.
    pub fn sees_job(&self, submitted_by: Option<&str>) -> bool {
        match &self.0 {
            None => true,
            Some(k) => k.has(Scope::Admin) || submitted_by == Some(k.id.as_str()),
        }
    }

    /// The submitter whose jobs a listing shows: none for every job.
    pub fn jobs_filter(&self) -> Option<String> {
        match &self.0 {
            Some(k) if !k.has(Scope::Admin) => Some(k.id.clone()),
            _ => None,
        }
    }
}

impl<S: Send + Sync> FromRequestParts<S> for Caller {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, _: &S) -> Result<Self, ApiError> {
        parts
            .extensions
            .get::<Caller>()
            .cloned()
            .ok_or_else(|| ApiError::internal("a handler ran without the access middleware"))
    }
}

/// The scope a request needs, by method and route (`None`: none, the probes and the
/// document).
pub fn required_scope(method: &Method, route: &str) -> Option<Scope> {
    match (method.as_str(), route) {
        (_, "/healthz" | "/readyz" | "/openapi.yaml") => None,
        (_, "/metrics") | ("DELETE", _) => Some(Scope::Admin),
        ("POST", "/v1/tires" | "/v1/jobs" | "/v1/jobs/{id}/cancel") => Some(Scope::Submit),
        _ => Some(Scope::Read),
    }
}

/// Whether a request writes (registers, deletes, submits, cancels): each gets an
/// audit line.
fn is_write(method: &Method, route: &str) -> bool {
    matches!(
        (method.as_str(), route),
        ("POST", "/v1/tires" | "/v1/jobs" | "/v1/jobs/{id}/cancel") | ("DELETE", _)
    )
}

/// A token bucket: `rate` tokens a second up to `burst`, one a request.
struct Bucket {
    tokens: f64,
    at: Instant,
}

/// The rate limit of each key.
#[derive(Debug, Clone, Copy)]
pub struct RateLimit {
    /// Requests a second, sustained.
    pub rate: f64,
    /// Requests at once after a pause.
    pub burst: u32,
}

/// Buckets beyond which those full again are forgotten (a full bucket is the same
/// as none), so that requests from ever new addresses cannot grow the map without end.
const BUCKETS_KEPT: usize = 4096;

/// A token bucket for each of many holders.
struct Buckets<K> {
    limit: RateLimit,
    by_holder: Mutex<HashMap<K, Bucket>>,
}

impl<K: std::hash::Hash + Eq + Clone> Buckets<K> {
    fn new(limit: RateLimit) -> Self {
        Self {
            limit,
            by_holder: Mutex::new(HashMap::new()),
        }
    }

    /// Takes one token from `holder`'s bucket (`take`), or only looks; either way
    /// says how long until one is there when there is none.
    fn draw(&self, holder: &K, take: bool) -> Result<(), Duration> {
        let RateLimit { rate, burst } = self.limit;
        let full = f64::from(burst);
        let now = Instant::now();
        let mut map = self.by_holder.lock().unwrap_or_else(|e| e.into_inner());
        let refill = |b: &mut Bucket| {
            let elapsed = now.duration_since(b.at).as_secs_f64();
            b.tokens = (b.tokens + elapsed * rate).min(full);
            b.at = now;
        };
        if !map.contains_key(holder) {
            if !take {
                return Ok(());
            }
            if map.len() >= BUCKETS_KEPT {
                map.retain(|_, b| {
                    refill(b);
                    b.tokens < full
                });
            }
        }
        let b = map.entry(holder.clone()).or_insert(Bucket {
            tokens: full,
            at: now,
        });
        refill(b);
        if b.tokens >= 1.0 {
            if take {
                b.tokens -= 1.0;
            }
            Ok(())
        } else {
            Err(Duration::from_secs_f64((1.0 - b.tokens) / rate))
        }
    }
}

/// Where failed authentications are counted: a client's address, an IPv6 one by
/// its /64 (what one host is usually given), or one bucket for requests whose
/// address is not known.
fn client_of(req: &Request) -> Option<std::net::IpAddr> {
    use std::net::{IpAddr, Ipv6Addr};
    let ip = req.extensions().get::<PeerAddr>()?.0.ip();
    Some(match ip {
        IpAddr::V6(v6) => match v6.to_ipv4_mapped() {
            Some(v4) => IpAddr::V4(v4),
            None => IpAddr::V6(Ipv6Addr::from_bits(v6.to_bits() & !0u128 >> 64 << 64)),
        },
        v4 => v4,
    })
}

/// The keys in force, by token hash, and their buckets.
pub struct Keys {
    by_hash: RwLock<HashMap<String, Arc<Key>>>,
    /// Requests of each key.
    buckets: Buckets<String>,
    /// Failed authentications of each client address.
    failures: Buckets<Option<std::net::IpAddr>>,
}

impl Keys {
    /// `limit` per key, `failures` per client address.
    pub fn new(limit: RateLimit, failures: RateLimit) -> Self {
        Self {
            by_hash: RwLock::new(HashMap::new()),
            buckets: Buckets::new(limit),
            failures: Buckets::new(failures),
        }
    }

    /// Re-reads the keys in force (not revoked) from the store; returns how many.
    pub async fn refresh(&self, store: &dyn KeyStore) -> Result<usize, super::store::StoreError> {
        let records = store.keys().await?;
        let mut map = HashMap::new();
        for r in records.into_iter().filter(|r| r.revoked_ms.is_none()) {
            // A stored scope this build does not know grants nothing.
            let scopes = r.scopes.split(',').filter_map(Scope::parse).collect();
            map.insert(r.hash, Arc::new(Key { id: r.id, scopes }));
        }
        let n = map.len();
        *self.by_hash.write().unwrap_or_else(|e| e.into_inner()) = map;
        Ok(n)
    }

    fn find(&self, token: &str) -> Option<Arc<Key>> {
        let hash = token_hash(token);
        self.by_hash
            .read()
            .unwrap_or_else(|e| e.into_inner())
            .get(&hash)
            .cloned()
    }
}

/// The bearer token of a request, if it sent one.
fn bearer(req: &Request) -> Option<&str> {
    let value = req.headers().get(header::AUTHORIZATION)?.to_str().ok()?;
    let (scheme, token) = value.trim().split_once(' ')?;
    scheme
        .eq_ignore_ascii_case("bearer")
        .then(|| token.trim())
        .filter(|t| !t.is_empty())
}

/// Lets a request in by its key, scope and rate (with keys on), hands the handlers
/// its [`Caller`], and writes the audit line of a write.
pub async fn authorize(State(state): State<AppState>, mut req: Request, next: Next) -> Response {
    let method = req.method().clone();
    let route = req
        .extensions()
        .get::<MatchedPath>()
        .map_or("unmatched", MatchedPath::as_str)
        .to_owned();
    let needed = required_scope(&method, &route);
    let decided = match (&state.keys, needed) {
        (None, _) | (_, None) => Ok(Caller(None)),
        (Some(keys), Some(scope)) => admit(keys, client_of(&req), bearer(&req), scope),
    };
    let (caller_id, response) = match decided {
        Ok(caller) => {
            let id = caller.key_id().map(str::to_owned);
            req.extensions_mut().insert(caller);
            (id, next.run(req).await)
        }
        Err((id, e)) => {
            let mut response = e.into_response();
            if carries_body(&req) {
                // Refused before its body is read, as a 413 or a 415 is: this
                // connection cannot carry another request, and a client's pool must
                // not reuse it as the server closes it (RFC 9112, section 9.6).
                response
                    .headers_mut()
                    .insert(header::CONNECTION, HeaderValue::from_static("close"));
            }
            (id, response)
        }
    };
    if is_write(&method, &route) {
        tracing::info!(
            target: "carcass::audit",
            key = caller_id.as_deref().unwrap_or("-"),
            method = %method,
            route = %route,
            status = response.status().as_u16(),
            "audit"
        );
    }
    response
}

/// Whether a request says a body follows its head (RFC 9112, section 6.3).
fn carries_body(req: &Request) -> bool {
    let h = req.headers();
    h.contains_key(header::TRANSFER_ENCODING)
        || h.get(header::CONTENT_LENGTH)
            .is_some_and(|v| v.as_bytes() != b"0")
}

/// The caller of a request with keys on, or the refusal (with the key's id, when known).
///
/// A client address out of failed authentications is refused before its token is
/// looked at, whatever it sends: were a key in force let through, the answers would
/// tell a guessed token from a wrong one at the full request rate.
fn admit(
    keys: &Keys,
    client: Option<std::net::IpAddr>,
    token: Option<&str>,
    scope: Scope,
) -> Result<Caller, (Option<String>, Box<ApiError>)> {
    if let Err(wait) = keys.failures.draw(&client, false) {
        return Err((None, Box::new(ApiError::auth_failures_limited(wait))));
    }
    let key = token.and_then(|t| keys.find(t));
    let Some(key) = key else {
        // This failure is counted; the next request waits when it was the last allowed.
        let _ = keys.failures.draw(&client, true);
        return Err((None, Box::new(ApiError::unauthorized(token.is_some()))));
    };
    let id = Some(key.id.clone());
    if !key.has(scope) {
        return Err((
            id,
            Box::new(ApiError::forbidden(scope.as_str(), &key.scopes)),
        ));
    }
    if let Err(wait) = keys.buckets.draw(&key.id, true) {
        return Err((id, Box::new(ApiError::rate_limited(wait))));
    }
    Ok(Caller(Some(key)))
}

/// Scopes on the command line: `read,submit`.
#[derive(Debug, Clone)]
pub struct Scopes(pub Vec<Scope>);

fn scopes_arg(s: &str) -> Result<Scopes, String> {
    parse_scopes(s).map(Scopes)
}

/// `carcass keys`: make, revoke and list API keys in the store `serve` reads.
#[derive(Debug, clap::Args)]
pub struct KeysArgs {
    #[command(subcommand)]
    pub command: KeysCommand,
}

#[derive(Debug, clap::Subcommand)]
pub enum KeysCommand {
    /// Make a key and print its token, once, on standard output (the store keeps
    /// only its SHA-256); its id and scopes go to standard error.
    Create {
        /// What the key may do, comma-separated: read, submit, admin.
        #[arg(long, value_parser = scopes_arg)]
        scope: Scopes,
        /// What the key is for (shown by `keys list`).
        #[arg(long)]
        name: Option<String>,
        #[command(flatten)]
        store: super::StoreArgs,
    },
    /// Revoke a key by its id; the server refuses it within about a second.
    Revoke {
        /// The key's id (as `keys create` and `keys list` show it).
        id: String,
        #[command(flatten)]
        store: super::StoreArgs,
    },
    /// List the keys: id, scopes, when made, whether revoked, name (never a token).
    List {
        #[command(flatten)]
        store: super::StoreArgs,
    },
}

/// The key store of `store`: the PostgreSQL database, or the key file beside the
/// SQLite store.
async fn open_keys(store: &super::StoreArgs) -> anyhow::Result<Arc<dyn KeyStore>> {
    Ok(match &store.database_url {
        Some(url) => {
            let options = super::store::StoreOptions::new(super::config::default_replica());
            Arc::new(super::store::pg::PgStore::connect(&url.0, options).await?)
        }
        None => Arc::new(super::store::sqlite::SqliteKeys::open(&store.data_dir)?),
    })
}

/// `carcass keys ...`.
pub fn keys(args: KeysArgs) -> anyhow::Result<()> {
    use super::clock::{now_ms, rfc3339};
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    runtime.block_on(async {
        match args.command {
            KeysCommand::Create { scope, name, store } => {
                let keys = open_keys(&store).await?;
                let key = new_key(scope.0, name, now_ms())?;
                keys.create_key(key.record.clone()).await?;
                eprintln!(
                    "key {} made with scopes {}; its token, shown only now:",
                    key.record.id, key.record.scopes
                );
                println!("{}", key.token);
            }
            KeysCommand::Revoke { id, store } => {
                let keys = open_keys(&store).await?;
                if !keys.revoke_key(id.clone(), now_ms()).await? {
                    anyhow::bail!("no key in force has the id {id}");
                }
                eprintln!("key {id} revoked");
            }
            KeysCommand::List { store } => {
                let keys = open_keys(&store).await?;
                println!("id            scopes              created                   revoked                   name");
                for k in keys.keys().await? {
                    println!(
                        "{:<13} {:<19} {:<25} {:<25} {}",
                        k.id,
                        k.scopes,
                        rfc3339(k.created_ms),
                        k.revoked_ms.map_or_else(|| "-".into(), rfc3339),
                        k.name.as_deref().unwrap_or("")
                    );
                }
            }
        }
        Ok(())
    })
}
