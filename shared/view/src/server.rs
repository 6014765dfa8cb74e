//! The view's servers: the Foxglove WebSocket protocol (`foxglove.websocket.v1`: the server's
//! info, its channels advertised, clients' subscriptions, message data) for Foxglove,
//! Lichtblick and the page; and the page itself over HTTP.
//!
//! Publishing never waits for a client: each client has its own queue, and a client too slow
//! to take its messages loses the newest ones it cannot hold, counted in [`Hub::dropped`]. The
//! frames' source (the bus, a recording) is never held up by a browser.

use std::collections::BTreeMap;
use std::io::ErrorKind;
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use crossbeam_channel::{Receiver, Sender, TrySendError};
use serde_json::json;
use tungstenite::Message as WsMessage;
use tungstenite::handshake::server::{ErrorResponse, Request, Response};

use crate::scene::{CHANNELS, MESSAGE_ENCODING, Message, SCHEMA_ENCODING};

/// The protocol's subprotocol name, as clients ask for it.
pub const SUBPROTOCOL: &str = "foxglove.websocket.v1";
/// The protocol's opcode of a message-data frame.
const MESSAGE_DATA: u8 = 1;
/// Messages a client may have waiting: about 40 frames' worth.
const CLIENT_QUEUE: usize = 256;
/// How long a client's thread waits for messages before it looks at what the client sent.
const POLL: Duration = Duration::from_millis(20);
/// A client that takes no bytes for this long is dropped.
const WRITE_TIMEOUT: Duration = Duration::from_secs(2);

const PAGE_HTML: &str = include_str!("../page/index.html");
const PAGE_JS: &str = include_str!("../page/viewer.js");

/// A channel's id in the protocol: its index in [`CHANNELS`] plus one.
fn channel_id(index: usize) -> u32 {
    index as u32 + 1
}

/// Fans messages out to the connected clients.
#[derive(Default)]
pub struct Hub {
    clients: Mutex<Vec<Sender<Arc<Message>>>>,
    dropped: AtomicU64,
}

impl Hub {
    /// Queues `messages` for every client, without waiting.
    pub fn publish(&self, messages: Vec<Message>) {
        let mut clients = self.clients.lock().unwrap_or_else(|p| p.into_inner());
        if clients.is_empty() {
            return;
        }
        for message in messages.into_iter().map(Arc::new) {
            clients.retain(|tx| match tx.try_send(message.clone()) {
                Ok(()) => true,
                Err(TrySendError::Full(_)) => {
                    self.dropped.fetch_add(1, Ordering::Relaxed);
                    true
                }
                Err(TrySendError::Disconnected(_)) => false,
            });
        }
    }

    /// Messages dropped because a client's queue was full.
    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }

    /// Clients connected now.
    pub fn clients(&self) -> usize {
        self.clients.lock().unwrap_or_else(|p| p.into_inner()).len()
    }

    fn join(&self) -> Receiver<Arc<Message>> {
        let (tx, rx) = crossbeam_channel::bounded(CLIENT_QUEUE);
        self.clients
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .push(tx);
        rx
    }
}

/// What a page's controls ask of a player (`POST /control`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Control {
    Play,
    Pause,
    /// Seconds from the recording's start.
    Seek(f64),
}

impl Control {
    /// `{"action": "play" | "pause" | "seek", "seconds": S}`.
    pub fn parse(body: &str) -> Result<Self, String> {
        let v: serde_json::Value =
            serde_json::from_str(body).map_err(|e| format!("expected a JSON object: {e}"))?;
        match v["action"].as_str() {
            Some("play") => Ok(Control::Play),
            Some("pause") => Ok(Control::Pause),
            Some("seek") => match v["seconds"].as_f64() {
                Some(s) if s.is_finite() && s >= 0.0 => Ok(Control::Seek(s)),
                _ => Err(format!(
                    "seek needs \"seconds\" ≥ 0, found {}",
                    v["seconds"]
                )),
            },
            _ => Err(format!(
                "expected \"action\": \"play\", \"pause\" or \"seek\", found {}",
                v["action"]
            )),
        }
    }
}

/// What `GET /info` answers: the page asks it where the WebSocket is and what it is watching.
pub type Info = Arc<dyn Fn() -> serde_json::Value + Send + Sync>;

/// Where the servers listen and what they say about themselves.
pub struct ServerConfig {
    pub ws: SocketAddr,
    /// The page's HTTP server (`None`: the WebSocket only).
    pub http: Option<SocketAddr>,
    /// The server's name in its `serverInfo`.
    pub name: String,
    pub info: Info,
    /// Where the page's controls go (a player); `None` refuses them.
    pub control: Option<Sender<Control>>,
    /// Web origins (`scheme://host[:port]`, lower-case) whose pages may connect and send
    /// controls besides the view's own page.
    pub allowed_origins: Vec<String>,
    /// The channels advertised, by index into [`CHANNELS`]: those the view sends
    /// ([`crate::View::channels`]).
    pub channels: Vec<usize>,
}

/// Which web pages may use the servers. A browser says which page a request comes from in
/// `Origin` (on every WebSocket handshake and every POST): without this check any page the
/// user opens could read the live stream from `ws://127.0.0.1:8765` or drive the player. The
/// view's own page is let in by the names of its address; other origins only by
/// configuration. A request without `Origin` is no browser's page (a native client, curl) and
/// is let in.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Origins {
    allowed: Vec<String>,
}

impl Origins {
    /// The page's own origins when it is served on `page` (loopback or any address: its
    /// loopback names; a given address: that one), and the `extra` ones.
    pub fn new(page: Option<SocketAddr>, extra: &[String]) -> Self {
        let mut allowed = Vec::new();
        if let Some(page) = page {
            let port = page.port();
            let ip = page.ip();
            if ip.is_loopback() || ip.is_unspecified() {
                allowed.extend([
                    format!("http://127.0.0.1:{port}"),
                    format!("http://localhost:{port}"),
                    format!("http://[::1]:{port}"),
                ]);
            }
            if !ip.is_loopback() && !ip.is_unspecified() {
                allowed.push(format!("http://{page}"));
            }
        }
        allowed.extend(extra.iter().map(|o| o.to_ascii_lowercase()));
        Origins { allowed }
    }

    /// Whether a request whose `Origin` header is `origin` may go on.
    pub fn allows(&self, origin: Option<&str>) -> bool {
        match origin {
            None => true,
            Some(o) => self
                .allowed
                .iter()
                .any(|a| a.eq_ignore_ascii_case(o.trim())),
        }
    }

    pub fn allowed(&self) -> &[String] {
        &self.allowed
    }

    /// The body of a refusal: what came, what is let in, how to let more in.
    fn refusal(&self, origin: &str) -> String {
        format!(
            "origin {origin:?} is not allowed: this view lets in pages from {} (add others with \
             --allow-origin or [view] allowed_origins)",
            if self.allowed.is_empty() {
                "no web origin".to_string()
            } else {
                self.allowed.join(", ")
            }
        )
    }
}

/// The running servers.
pub struct Server {
    pub hub: Arc<Hub>,
    pub ws_addr: SocketAddr,
    pub http_addr: Option<SocketAddr>,
}

#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    #[error("cannot listen on {addr} ({what}): {source}")]
    Listen {
        what: &'static str,
        addr: SocketAddr,
        source: std::io::Error,
    },
    #[error("cannot serve the page on {addr}: {detail}")]
    Http { addr: SocketAddr, detail: String },
}

/// Binds both servers and serves them on their own threads.
pub fn start(config: ServerConfig) -> Result<Server, ServeError> {
    let listener = TcpListener::bind(config.ws).map_err(|source| ServeError::Listen {
        what: "Foxglove WebSocket",
        addr: config.ws,
        source,
    })?;
    let ws_addr = listener.local_addr().map_err(|source| ServeError::Listen {
        what: "Foxglove WebSocket",
        addr: config.ws,
        source,
    })?;
    let hub = Arc::new(Hub::default());
    let http_addr = match config.http {
        Some(addr) => Some(serve_page(
            addr,
            ws_addr,
            config.info.clone(),
            config.control,
            &config.allowed_origins,
        )?),
        None => None,
    };
    // The page's origins are known once it is bound.
    let origins = Origins::new(http_addr, &config.allowed_origins);
    let (name, accepting) = (config.name, hub.clone());
    let channels: Arc<[usize]> = config.channels.into();
    std::thread::Builder::new()
        .name("view-ws".into())
        .spawn(move || {
            for stream in listener.incoming().flatten() {
                let (hub, name) = (accepting.clone(), name.clone());
                let (origins, channels) = (origins.clone(), channels.clone());
                let _ = std::thread::Builder::new()
                    .name("view-client".into())
                    .spawn(move || {
                        let peer = stream.peer_addr().ok();
                        if let Err(e) = serve_client(stream, &hub, &name, &origins, &channels) {
                            tracing::debug!("client {peer:?}: {e}");
                        }
                    });
            }
        })
        .map_err(|source| ServeError::Listen {
            what: "Foxglove WebSocket thread",
            addr: ws_addr,
            source,
        })?;
    Ok(Server {
        hub,
        ws_addr,
        http_addr,
    })
}

/// Answers the handshake with the protocol's subprotocol where the client asks for it; a
/// browser's page from an origin not let in gets 403.
#[allow(clippy::result_large_err)] // tungstenite's callback type
fn negotiate(
    request: &Request,
    mut response: Response,
    origins: &Origins,
) -> Result<Response, ErrorResponse> {
    let origin = request
        .headers()
        .get("Origin")
        .map(|v| v.to_str().unwrap_or("(not text)"));
    if !origins.allows(origin) {
        let origin = origin.unwrap_or_default();
        tracing::warn!("refused a WebSocket handshake from origin {origin:?}");
        let mut refusal = ErrorResponse::new(Some(origins.refusal(origin)));
        *refusal.status_mut() = tungstenite::http::StatusCode::FORBIDDEN;
        return Err(refusal);
    }
    let asked = request
        .headers()
        .get_all("Sec-WebSocket-Protocol")
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(','))
        .any(|p| p.trim() == SUBPROTOCOL);
    if asked {
        response.headers_mut().insert(
            "Sec-WebSocket-Protocol",
            SUBPROTOCOL.parse().expect("a valid header value"),
        );
    }
    Ok(response)
}

fn serve_client(
    stream: TcpStream,
    hub: &Hub,
    name: &str,
    origins: &Origins,
    advertised: &[usize],
) -> Result<(), String> {
    stream.set_nodelay(true).map_err(|e| e.to_string())?;
    stream
        .set_write_timeout(Some(WRITE_TIMEOUT))
        .map_err(|e| e.to_string())?;
    let mut socket = tungstenite::accept_hdr(stream, |request: &Request, response: Response| {
        negotiate(request, response, origins)
    })
    .map_err(|e| e.to_string())?;
    // Reads only look: the thread's wait is on its queue.
    socket
        .get_ref()
        .set_read_timeout(Some(Duration::from_millis(1)))
        .map_err(|e| e.to_string())?;
    let info = json!({
        "op": "serverInfo",
        "name": name,
        "capabilities": [],
        "supportedEncodings": [],
        "metadata": {},
        "sessionId": format!("{}", seeker_frames::monotonic_ns()),
    });
    let channels: Vec<_> = CHANNELS
        .iter()
        .enumerate()
        .filter(|(i, _)| advertised.contains(i))
        .map(|(i, c)| {
            json!({
                "id": channel_id(i),
                "topic": c.topic,
                "encoding": MESSAGE_ENCODING,
                "schemaName": c.schema_name,
                "schema": c.schema,
                "schemaEncoding": SCHEMA_ENCODING,
            })
        })
        .collect();
    let advertise = json!({ "op": "advertise", "channels": channels });
    for m in [info, advertise] {
        socket
            .send(WsMessage::text(m.to_string()))
            .map_err(|e| e.to_string())?;
    }
    let queue = hub.join();
    // Channel index → the client's subscription id.
    let mut subscriptions: BTreeMap<usize, u32> = BTreeMap::new();
    loop {
        if let Ok(first) = queue.recv_timeout(POLL) {
            let mut next = Some(first);
            while let Some(message) = next {
                if let Some(&sub) = subscriptions.get(&message.channel) {
                    socket
                        .write(WsMessage::binary(message_data(sub, &message)))
                        .map_err(|e| e.to_string())?;
                }
                next = queue.try_recv().ok();
            }
            socket.flush().map_err(|e| e.to_string())?;
        }
        loop {
            match socket.read() {
                Ok(WsMessage::Text(text)) => client_op(&text, advertised, &mut subscriptions),
                Ok(WsMessage::Close(_)) => return Ok(()),
                Ok(_) => {}
                Err(tungstenite::Error::Io(e))
                    if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) =>
                {
                    break;
                }
                Err(e) => return Err(e.to_string()),
            }
        }
    }
}

/// A message-data frame: opcode, subscription id, log time, payload (little-endian).
pub fn message_data(subscription: u32, message: &Message) -> Vec<u8> {
    let mut out = Vec::with_capacity(13 + message.payload.len());
    out.push(MESSAGE_DATA);
    out.extend_from_slice(&subscription.to_le_bytes());
    out.extend_from_slice(&message.log_time_ns.to_le_bytes());
    out.extend_from_slice(&message.payload);
    out
}

/// Takes in a client's `subscribe` or `unsubscribe`; anything else is ignored, as the
/// protocol allows a server that offers no other capability.
fn client_op(text: &str, advertised: &[usize], subscriptions: &mut BTreeMap<usize, u32>) {
    let Ok(v) = serde_json::from_str::<serde_json::Value>(text) else {
        tracing::debug!("a client sent text that is not JSON");
        return;
    };
    match v["op"].as_str() {
        Some("subscribe") => {
            for s in v["subscriptions"].as_array().into_iter().flatten() {
                let (Some(id), Some(channel)) = (s["id"].as_u64(), s["channelId"].as_u64()) else {
                    continue;
                };
                let index = (channel as usize).wrapping_sub(1);
                if advertised.contains(&index) {
                    subscriptions.insert(index, id as u32);
                }
            }
        }
        Some("unsubscribe") => {
            let ids: Vec<u64> = v["subscriptionIds"]
                .as_array()
                .into_iter()
                .flatten()
                .filter_map(|id| id.as_u64())
                .collect();
            subscriptions.retain(|_, sub| !ids.contains(&u64::from(*sub)));
        }
        _ => {}
    }
}

fn serve_page(
    addr: SocketAddr,
    ws: SocketAddr,
    info: Info,
    control: Option<Sender<Control>>,
    allowed_origins: &[String],
) -> Result<SocketAddr, ServeError> {
    let server = tiny_http::Server::http(addr).map_err(|e| ServeError::Http {
        addr,
        detail: e.to_string(),
    })?;
    let bound = server
        .server_addr()
        .to_ip()
        .ok_or_else(|| ServeError::Http {
            addr,
            detail: "not an IP address".into(),
        })?;
    let origins = Origins::new(Some(bound), allowed_origins);
    std::thread::Builder::new()
        .name("view-http".into())
        .spawn(move || {
            for mut request in server.incoming_requests() {
                let response = route(&mut request, ws, &info, control.as_ref(), &origins);
                let _ = request.respond(response);
            }
        })
        .map_err(|e| ServeError::Http {
            addr,
            detail: e.to_string(),
        })?;
    Ok(bound)
}

type Reply = tiny_http::Response<std::io::Cursor<Vec<u8>>>;

fn reply(status: u16, content_type: &str, body: impl Into<Vec<u8>>) -> Reply {
    let header =
        tiny_http::Header::from_bytes("Content-Type", content_type).expect("a valid header");
    tiny_http::Response::from_data(body.into())
        .with_status_code(status)
        .with_header(header)
}

fn route(
    request: &mut tiny_http::Request,
    ws: SocketAddr,
    info: &Info,
    control: Option<&Sender<Control>>,
    origins: &Origins,
) -> Reply {
    use tiny_http::Method;
    let path = request.url().split('?').next().unwrap_or("").to_string();
    // Whatever changes something (a POST) must come from a page let in.
    if *request.method() != Method::Get {
        let origin = request
            .headers()
            .iter()
            .find(|h| h.field.equiv("Origin"))
            .map(|h| h.value.as_str().to_string());
        if !origins.allows(origin.as_deref()) {
            let origin = origin.unwrap_or_default();
            tracing::warn!("refused {} {path} from origin {origin:?}", request.method());
            return reply(403, "text/plain", origins.refusal(&origin));
        }
    }
    match (request.method(), path.as_str()) {
        (Method::Get, "/" | "/index.html") => reply(200, "text/html; charset=utf-8", PAGE_HTML),
        (Method::Get, "/viewer.js") => reply(200, "text/javascript; charset=utf-8", PAGE_JS),
        (Method::Get, "/info") => {
            let mut v = info();
            v["ws_port"] = json!(ws.port());
            reply(200, "application/json", v.to_string())
        }
        (Method::Post, "/control") => {
            let Some(control) = control else {
                return reply(404, "text/plain", "this view is live: it has no playback");
            };
            let mut body = String::new();
            if let Err(e) = std::io::Read::read_to_string(request.as_reader(), &mut body) {
                return reply(400, "text/plain", e.to_string());
            }
            match Control::parse(&body) {
                Ok(c) => {
                    let _ = control.send(c);
                    reply(200, "application/json", "{}")
                }
                Err(e) => reply(400, "text/plain", e),
            }
        }
        _ => reply(404, "text/plain", format!("no such page: {path}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn controls_parse_and_bad_ones_say_what_was_expected() {
        assert_eq!(Control::parse(r#"{"action":"play"}"#), Ok(Control::Play));
        assert_eq!(
            Control::parse(r#"{"action":"seek","seconds":2.5}"#),
            Ok(Control::Seek(2.5))
        );
        let e = Control::parse(r#"{"action":"seek","seconds":-1}"#).unwrap_err();
        assert!(e.contains("≥ 0") && e.contains("-1"), "{e}");
        let e = Control::parse(r#"{"action":"rewind"}"#).unwrap_err();
        assert!(e.contains("\"rewind\""), "{e}");
        assert!(Control::parse("play").unwrap_err().contains("JSON"));
    }

    #[test]
    fn the_page_lets_in_its_own_origin_and_the_configured_ones_only() {
        let local = Origins::new(Some("127.0.0.1:8080".parse().unwrap()), &[]);
        for own in [
            "http://127.0.0.1:8080",
            "http://localhost:8080",
            "http://[::1]:8080",
            "HTTP://LOCALHOST:8080",
        ] {
            assert!(local.allows(Some(own)), "{own}");
        }
        for foreign in [
            "http://evil.example",
            "http://127.0.0.1:8081",
            "https://127.0.0.1:8080",
            "http://localhost:8080.evil.example",
            "null",
            "",
        ] {
            assert!(!local.allows(Some(foreign)), "{foreign}");
        }
        assert!(local.allows(None), "no Origin: not a browser's page");
        let any = Origins::new(
            Some("0.0.0.0:9000".parse().unwrap()),
            &["https://App.Foxglove.dev".into()],
        );
        assert!(any.allows(Some("http://localhost:9000")));
        assert!(any.allows(Some("https://app.foxglove.dev")));
        assert!(
            !any.allows(Some("http://lab-pc:9000")),
            "by configuration only"
        );
        let lab = Origins::new(Some("10.0.0.2:8080".parse().unwrap()), &[]);
        assert_eq!(lab.allowed(), ["http://10.0.0.2:8080"]);
        let none = Origins::new(None, &[]);
        assert!(!none.allows(Some("http://127.0.0.1:8080")) && none.allows(None));
        let e = local.refusal("http://evil.example");
        assert!(
            e.contains("\"http://evil.example\"") && e.contains("http://127.0.0.1:8080"),
            "{e}"
        );
    }

    #[test]
    fn a_full_client_queue_drops_and_counts_without_waiting() {
        let hub = Hub::default();
        let rx = hub.join();
        let message = || Message {
            channel: 0,
            log_time_ns: 1,
            payload: b"{}".to_vec(),
        };
        hub.publish((0..CLIENT_QUEUE + 10).map(|_| message()).collect());
        assert_eq!(hub.dropped(), 10);
        assert_eq!(rx.len(), CLIENT_QUEUE);
        drop(rx);
        hub.publish(vec![message()]);
        assert_eq!(hub.clients(), 0, "a gone client is forgotten");
    }

    #[test]
    fn message_data_is_opcode_subscription_time_payload() {
        let m = Message {
            channel: 2,
            log_time_ns: 0x0102_0304_0506_0708,
            payload: b"{}".to_vec(),
        };
        let bytes = message_data(9, &m);
        assert_eq!(bytes[0], 1);
        assert_eq!(&bytes[1..5], &9u32.to_le_bytes());
        assert_eq!(&bytes[5..13], &0x0102_0304_0506_0708u64.to_le_bytes());
        assert_eq!(&bytes[13..], b"{}");
    }

    #[test]
    fn subscriptions_follow_the_clients_ops() {
        let mut subs = BTreeMap::new();
        // Channel 7 (/activities) exists, but a role's view does not advertise it.
        let advertised = crate::scene::channels_of(false);
        client_op(
            r#"{"op":"subscribe","subscriptions":[{"id":4,"channelId":2},{"id":5,"channelId":99},{"id":6,"channelId":7}]}"#,
            &advertised,
            &mut subs,
        );
        assert_eq!(subs, BTreeMap::from([(1, 4)]));
        client_op(
            r#"{"op":"unsubscribe","subscriptionIds":[4]}"#,
            &advertised,
            &mut subs,
        );
        assert!(subs.is_empty());
        client_op("not json", &advertised, &mut subs);
    }
}
