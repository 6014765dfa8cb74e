//! The settings of a run across hosts: the network's endpoints and doors, and the bridge's.

use super::*;

/// Where a bridge meets the other hosts over zenoh, and who is let in.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, clap::Args)]
#[serde(rename_all = "kebab-case")]
pub struct NetArgs {
    /// Zenoh endpoints to listen on, e.g. tls/10.0.0.1:7447 (comma-separated).
    #[arg(long, env = "SEEKER_NET_LISTEN", value_delimiter = ',')]
    pub net_listen: Vec<String>,
    /// Zenoh endpoints of the other hosts, e.g. tls/10.0.0.1:7447 (comma-separated).
    #[arg(long, env = "SEEKER_NET_CONNECT", value_delimiter = ',')]
    pub net_connect: Vec<String>,
    /// The run's name on the network: both hosts of a run use the same one.
    #[arg(long, env = "SEEKER_NET_RUN", default_value = "run")]
    pub net_run: String,
    /// The certificate authority (PEM) whose certificates are let in: `tls/` endpoints need
    /// it, this host's certificate and its key. Both ends of a link prove themselves.
    #[arg(long)]
    pub net_tls_ca: Option<PathBuf>,
    /// This host's certificate (PEM), signed by --net-tls-ca.
    #[arg(long)]
    pub net_tls_certificate: Option<PathBuf>,
    /// This host's private key (PEM).
    #[arg(long)]
    pub net_tls_key: Option<PathBuf>,
    /// Allow `tcp/` endpoints: plain TCP, no authentication, so any host that reaches the port
    /// can publish into the run and read it. An explicit choice, warned of.
    #[arg(long)]
    pub net_plain: bool,
}

impl Default for NetArgs {
    fn default() -> Self {
        Self {
            net_listen: Vec::new(),
            net_connect: Vec::new(),
            net_run: "run".into(),
            net_tls_ca: None,
            net_tls_certificate: None,
            net_tls_key: None,
            net_plain: false,
        }
    }
}

/// How a host's zenoh links are secured.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Doors {
    /// TLS with both ends authenticated by certificates of one authority.
    Tls {
        ca: PathBuf,
        certificate: PathBuf,
        key: PathBuf,
    },
    /// Plain TCP, chosen explicitly.
    Plain,
    /// No endpoint at all (nothing to secure).
    None,
}

#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DoorsError {
    #[error(
        "{endpoint}: plain TCP lets in any host that reaches the port (it can publish into the \
         run and read it); use a tls/ endpoint with a CA, a certificate and a key, or choose \
         plain TCP explicitly ([net] plain = true, --net-plain)"
    )]
    PlainNotChosen { endpoint: String },
    #[error("{endpoint}: a tls/ endpoint needs {missing}")]
    TlsIncomplete {
        endpoint: String,
        missing: &'static str,
    },
    #[error(
        "{endpoint}: expected a tls/HOST:PORT endpoint (or tcp/HOST:PORT where plain TCP is \
         chosen)"
    )]
    Protocol { endpoint: String },
    #[error(
        "tls/ and tcp/ endpoints mixed ({tls} and {tcp}): a host's links are all secured or \
         all plain"
    )]
    Mixed { tls: String, tcp: String },
    #[error(
        "plain TCP is chosen but {found} is given: a plain run has no certificates (leave \
         them out, or drop plain)"
    )]
    PlainWithCertificates { found: &'static str },
}

impl NetArgs {
    /// How these endpoints are secured, checked: `tls/` endpoints with a CA, a certificate and
    /// a key; `tcp/` ones only where plain TCP is chosen; never both.
    pub fn doors(&self) -> Result<Doors, DoorsError> {
        let endpoints: Vec<&String> = self.net_listen.iter().chain(&self.net_connect).collect();
        let of = |scheme: &str| endpoints.iter().find(|e| e.starts_with(scheme)).copied();
        if let Some(other) = endpoints
            .iter()
            .find(|e| !e.starts_with("tls/") && !e.starts_with("tcp/"))
        {
            return Err(DoorsError::Protocol {
                endpoint: other.to_string(),
            });
        }
        let named = [
            ("--net-tls-ca", self.net_tls_ca.is_some()),
            ("--net-tls-certificate", self.net_tls_certificate.is_some()),
            ("--net-tls-key", self.net_tls_key.is_some()),
        ];
        match (of("tls/"), of("tcp/")) {
            (Some(tls), Some(tcp)) => Err(DoorsError::Mixed {
                tls: tls.clone(),
                tcp: tcp.clone(),
            }),
            (None, Some(tcp)) if !self.net_plain => Err(DoorsError::PlainNotChosen {
                endpoint: tcp.clone(),
            }),
            (Some(_), None) if self.net_plain => Err(DoorsError::PlainWithCertificates {
                found: "a tls/ endpoint",
            }),
            (_, _) if self.net_plain => match named.iter().find(|(_, given)| *given) {
                Some((flag, _)) => Err(DoorsError::PlainWithCertificates { found: flag }),
                None if endpoints.is_empty() => Ok(Doors::None),
                None => Ok(Doors::Plain),
            },
            (Some(tls), None) => match (
                &self.net_tls_ca,
                &self.net_tls_certificate,
                &self.net_tls_key,
            ) {
                (Some(ca), Some(certificate), Some(key)) => Ok(Doors::Tls {
                    ca: ca.clone(),
                    certificate: certificate.clone(),
                    key: key.clone(),
                }),
                _ => Err(DoorsError::TlsIncomplete {
                    endpoint: tls.clone(),
                    missing: named
                        .iter()
                        .find(|(_, given)| !given)
                        .map(|(flag, _)| *flag)
                        .expect("one is missing"),
                }),
            },
            (None, _) => Ok(Doors::None),
        }
    }
}

/// Which way a bridge carries the frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Direction {
    /// From this host's bus to the other hosts.
    Send,
    /// From the other hosts to this host's bus (this host's source).
    Receive,
}

impl Direction {
    pub fn name(self) -> String {
        clap::ValueEnum::to_possible_value(&self)
            .expect("no direction is hidden")
            .get_name()
            .to_string()
    }
}

/// `bridge`: one frame service between this host's bus and another host's.
#[derive(Debug, Clone, PartialEq, Serialize, clap::Args)]
#[serde(rename_all = "kebab-case")]
pub struct BridgeSettings {
    /// send (this host's bus to the other hosts) or receive (theirs to this host's bus, as
    /// its source).
    #[arg(value_enum)]
    #[serde(skip)]
    pub direction: Direction,
    #[command(flatten)]
    #[serde(flatten)]
    pub net: NetArgs,
    /// The frame service to carry (the pipeline crosses hosts at the tracks).
    #[arg(long, default_value = "track", value_parser = ["track"])]
    pub topic: String,
    #[command(flatten)]
    #[serde(flatten)]
    pub upstream: Upstream,
    /// Sending: append every frame handed to the network to this ledger, with its stamps (the
    /// supervisor counts what its host forwarded from it, and what each crash there cost, a
    /// killed bridge's frames too). A directory of segments, as the classifier's.
    #[arg(long)]
    pub ledger: Option<PathBuf>,
    /// Frames to a ledger segment.
    #[arg(long, default_value_t = seeker_report::ledger::SEGMENT_RECORDS)]
    pub ledger_segment: u64,
}
