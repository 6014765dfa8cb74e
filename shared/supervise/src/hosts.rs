//! `[hosts]`: where each service of the pipeline runs when it spans hosts. One config serves
//! every host of the run; each host's supervisor is started with `--host NAME` and runs its
//! share, plus the bridge at the cut. The bridge carries tracks, so the pipeline crosses hosts
//! there: the source and the tracker on one host, the feature server and the classifier on
//! the other.

use std::collections::BTreeMap;
use std::path::PathBuf;

use serde::Deserialize;

use seeker_protocol::ServiceKind;
use seeker_protocol::services::{Half, Placed};
use seeker_protocol::settings::NetArgs;

/// `[hosts.NAME]`: one host's services and where it meets the others over zenoh.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct HostConfig {
    pub services: Vec<String>,
    /// Zenoh endpoints this host listens on, e.g. "tcp/0.0.0.0:7447".
    #[serde(default)]
    pub listen: Vec<String>,
    /// Zenoh endpoints of the other hosts, e.g. "tcp/192.168.1.20:7447".
    #[serde(default)]
    pub connect: Vec<String>,
}

/// `[net]`: what every host of a run shares, and its doors: TLS with a certificate per host
/// from one authority, or plain TCP chosen explicitly.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct NetConfig {
    /// The run's name on the network (the same on every host of the run).
    pub run: String,
    /// The certificate authority (PEM) whose certificates are let in.
    #[serde(default)]
    pub ca: Option<PathBuf>,
    /// This host's certificate and key (PEM); `{host}` stands for `--host`'s name, so one
    /// config names every host's.
    #[serde(default)]
    pub certificate: Option<PathBuf>,
    #[serde(default)]
    pub key: Option<PathBuf>,
    /// Plain TCP (`tcp/` endpoints): no authentication at all.
    #[serde(default)]
    pub plain: bool,
}

impl Default for NetConfig {
    fn default() -> Self {
        Self {
            run: "run".into(),
            ca: None,
            certificate: None,
            key: None,
            plain: false,
        }
    }
}

/// What a path of `[net]` stands for on host `host`.
const HOST_IN_PATH: &str = "{host}";

impl NetConfig {
    /// The bridges' settings on `host` (its name put into the certificates' paths), without
    /// endpoints: the placement, or the command line, gives those.
    pub fn args(&self, host: Option<&str>) -> Result<NetArgs, PlacementError> {
        let on_host = |key: &'static str, path: &Option<PathBuf>| {
            let Some(path) = path else {
                return Ok(None);
            };
            let text = path.to_string_lossy();
            if !text.contains(HOST_IN_PATH) {
                return Ok(Some(path.clone()));
            }
            match host {
                Some(host) => Ok(Some(PathBuf::from(text.replace(HOST_IN_PATH, host)))),
                None => Err(PlacementError::HostInPath {
                    key,
                    path: text.into_owned(),
                }),
            }
        };
        Ok(NetArgs {
            net_listen: Vec::new(),
            net_connect: Vec::new(),
            net_run: self.run.clone(),
            net_tls_ca: on_host("ca", &self.ca)?,
            net_tls_certificate: on_host("certificate", &self.certificate)?,
            net_tls_key: on_host("key", &self.key)?,
            net_plain: self.plain,
        })
    }
}

/// What one host runs of a placed pipeline.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Share {
    /// Every service: an ordinary run.
    Whole,
    /// The source and the tracker, forwarding the tracks.
    Sends,
    /// The feature server and the classifier, taking the tracks from the bridge.
    Receives,
}

/// A host's share of the run, and where its bridge meets the other host's (a split run's).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Placement {
    pub share: Share,
    pub net: Option<NetArgs>,
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum PlacementError {
    #[error("--host {found:?}: the config places services on {known}")]
    UnknownHost { found: String, known: String },
    #[error(
        "hosts.{host}.services: expected a pipeline service (source, vision-sim, replay, \
         ekf-tracker, feature-server, crf-classifier), found {found:?}"
    )]
    UnknownService { host: String, found: String },
    #[error("{service} is placed on both hosts.{first} and hosts.{second}")]
    Twice {
        service: String,
        first: String,
        second: String,
    },
    #[error("{service} is placed on no host (every pipeline service needs one)")]
    Unplaced { service: String },
    #[error(
        "hosts.{host}.services: the pipeline crosses hosts at the tracks (the bridge carries \
         them): the source and ekf-tracker on one host, feature-server and crf-classifier on \
         the other; found {found:?}"
    )]
    Cut { host: String, found: Vec<String> },
    #[error(
        "hosts.{host} runs no pipeline service: place the source and ekf-tracker, or feature-server and crf-classifier, on it"
    )]
    Idle { host: String },
    #[error(
        "hosts.{host}: neither listen nor connect: the hosts of a split run meet at zenoh \
         endpoints (one listens, e.g. \"tcp/0.0.0.0:7447\", the other connects to it)"
    )]
    NoEndpoint { host: String },
    #[error(
        "net.{key} {path:?} names {{host}}: run with --host NAME (the host whose file it is), \
         or name the file itself"
    )]
    HostInPath { key: &'static str, path: String },
}

/// Host `host`'s share of the run placed by `hosts`, checked as a whole: every pipeline
/// service on exactly one host, the cut at the tracks, endpoints where the hosts meet.
pub fn place(
    hosts: &BTreeMap<String, HostConfig>,
    net: &NetConfig,
    host: &str,
) -> Result<Placement, PlacementError> {
    let Some(this) = hosts.get(host) else {
        let known = if hosts.is_empty() {
            "no host (the config has no [hosts.NAME] tables)".to_string()
        } else {
            hosts.keys().cloned().collect::<Vec<_>>().join(", ")
        };
        return Err(PlacementError::UnknownHost {
            found: host.to_string(),
            known,
        });
    };
    let mut placed: BTreeMap<Placed, &str> = BTreeMap::new();
    for (name, config) in hosts {
        for service in &config.services {
            let Some(kind) = ServiceKind::placed(service) else {
                return Err(PlacementError::UnknownService {
                    host: name.clone(),
                    found: service.to_string(),
                });
            };
            if let Some(first) = placed.insert(kind, name) {
                return Err(PlacementError::Twice {
                    service: kind.name().to_string(),
                    first: first.to_string(),
                    second: name.clone(),
                });
            }
        }
    }
    if let Some(service) = Placed::ALL.iter().find(|s| !placed.contains_key(s)) {
        return Err(PlacementError::Unplaced {
            service: service.name().to_string(),
        });
    }
    let half =
        |h: Half| -> Vec<Placed> { Placed::ALL.into_iter().filter(|s| s.half() == h).collect() };
    let (first_half, second_half) = (half(Half::First), half(Half::Second));
    // Each half on one host: a cut elsewhere is refused whichever host is started.
    for half in [&first_half, &second_half] {
        if let Some(split) = half.iter().find(|s| placed[s] != placed[&half[0]]) {
            let name = placed[split];
            return Err(PlacementError::Cut {
                host: name.to_string(),
                found: hosts[name].services.clone(),
            });
        }
    }
    let holds = |half: &[Placed]| half.iter().all(|s| placed[s] == host);
    let share = match (holds(&first_half), holds(&second_half)) {
        (true, true) => Share::Whole,
        (true, false) => Share::Sends,
        (false, true) => Share::Receives,
        (false, false) => {
            return Err(PlacementError::Idle {
                host: host.to_string(),
            });
        }
    };
    let net = if share == Share::Whole {
        None
    } else {
        if this.listen.is_empty() && this.connect.is_empty() {
            return Err(PlacementError::NoEndpoint {
                host: host.to_string(),
            });
        }
        Some(NetArgs {
            net_listen: this.listen.clone(),
            net_connect: this.connect.clone(),
            ..net.args(Some(host))?
        })
    };
    Ok(Placement { share, net })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn host(services: &[&str], listen: &[&str], connect: &[&str]) -> HostConfig {
        let strings = |v: &[&str]| v.iter().map(|s| s.to_string()).collect();
        HostConfig {
            services: strings(services),
            listen: strings(listen),
            connect: strings(connect),
        }
    }

    fn two(a: &[&str], b: &[&str]) -> BTreeMap<String, HostConfig> {
        BTreeMap::from([
            ("a".to_string(), host(a, &[], &["tcp/10.0.0.2:7447"])),
            ("b".to_string(), host(b, &["tcp/0.0.0.0:7447"], &[])),
        ])
    }

    #[test]
    fn the_issue_placement_gives_each_host_its_half_and_its_endpoints() {
        let hosts = two(
            &["vision-sim", "ekf-tracker"],
            &["feature-server", "crf-classifier"],
        );
        let net = NetConfig {
            run: "lab".into(),
            ..NetConfig::default()
        };
        let a = place(&hosts, &net, "a").unwrap();
        assert_eq!(a.share, Share::Sends);
        let endpoints = |listen: &str, connect: &str| {
            let list = |e: &str| e.split_terminator(',').map(String::from).collect();
            Some(NetArgs {
                net_listen: list(listen),
                net_connect: list(connect),
                net_run: "lab".into(),
                ..NetArgs::default()
            })
        };
        assert_eq!(a.net, endpoints("", "tcp/10.0.0.2:7447"));
        let b = place(&hosts, &net, "b").unwrap();
        assert_eq!(b.share, Share::Receives);
        assert_eq!(b.net, endpoints("tcp/0.0.0.0:7447", ""));
        // Every name of the source means the source.
        for name in ["source", "vision-sim", "replay"] {
            let hosts = two(
                &[name, "ekf-tracker"],
                &["feature-server", "crf-classifier"],
            );
            assert_eq!(place(&hosts, &net, "a").unwrap().share, Share::Sends);
        }
    }

    #[test]
    fn one_host_with_every_service_is_an_ordinary_run() {
        let hosts = BTreeMap::from([(
            "here".to_string(),
            host(
                &["source", "ekf-tracker", "feature-server", "crf-classifier"],
                &[],
                &[],
            ),
        )]);
        let p = place(&hosts, &NetConfig::default(), "here").unwrap();
        assert_eq!(p.share, Share::Whole);
        assert_eq!(p.net, None);
    }

    /// Each way a placement can be wrong is refused, naming the host and what it found.
    #[test]
    fn every_bad_placement_is_refused_by_name() {
        let net = NetConfig::default();
        let good_a = ["vision-sim", "ekf-tracker"];
        let good_b = ["feature-server", "crf-classifier"];
        let err = |hosts: &BTreeMap<String, HostConfig>, h: &str| {
            place(hosts, &net, h).unwrap_err().to_string()
        };
        let e = err(&two(&good_a, &good_b), "c");
        assert!(e.contains("\"c\"") && e.contains("a, b"), "{e}");
        let e = err(&two(&["vision-sim", "ekf-tracker", "viewer"], &good_b), "a");
        assert!(e.contains("hosts.a") && e.contains("\"viewer\""), "{e}");
        let e = err(&two(&good_a, &["ekf-tracker", "feature-server"]), "a");
        assert!(
            e.contains("ekf-tracker") && e.contains("hosts.a and hosts.b"),
            "{e}"
        );
        let e = err(&two(&good_a, &["feature-server"]), "a");
        assert!(e.contains("crf-classifier is placed on no host"), "{e}");
        // A cut after the feature server: refused on either host.
        let cut = two(
            &["replay", "ekf-tracker", "feature-server"],
            &["crf-classifier"],
        );
        for h in ["a", "b"] {
            let e = err(&cut, h);
            assert!(e.contains("crosses hosts at the tracks"), "{e}");
        }
        // A host with no endpoints cannot meet the other.
        let mut hosts = two(&good_a, &good_b);
        hosts.get_mut("b").unwrap().listen.clear();
        let e = err(&hosts, "b");
        assert!(
            e.contains("hosts.b") && e.contains("neither listen nor connect"),
            "{e}"
        );
    }

    /// One config names every host's certificate: `{host}` is the name `--host` gives, and a
    /// path that needs it without one is refused by name.
    #[test]
    fn the_certificates_paths_name_the_host_started() {
        let net = NetConfig {
            run: "lab".into(),
            ca: Some("certs/ca.pem".into()),
            certificate: Some("certs/{host}.pem".into()),
            key: Some("certs/{host}.key".into()),
            plain: false,
        };
        let hosts = two(
            &["vision-sim", "ekf-tracker"],
            &["feature-server", "crf-classifier"],
        );
        let b = place(&hosts, &net, "b").unwrap().net.unwrap();
        assert_eq!(b.net_tls_ca, Some("certs/ca.pem".into()));
        assert_eq!(b.net_tls_certificate, Some("certs/b.pem".into()));
        assert_eq!(b.net_tls_key, Some("certs/b.key".into()));
        assert_eq!((b.net_run.as_str(), b.net_plain), ("lab", false));
        let e = net.args(None).unwrap_err().to_string();
        assert!(
            e.contains("net.certificate") && e.contains("{host}") && e.contains("--host"),
            "{e}"
        );
        let named = NetConfig {
            certificate: Some("certs/recognizer.pem".into()),
            key: None,
            ..net
        };
        let args = named.args(None).unwrap();
        assert_eq!(
            args.net_tls_certificate,
            Some("certs/recognizer.pem".into())
        );
    }
}
