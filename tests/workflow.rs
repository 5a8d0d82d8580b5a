//! The vehicle workflows called as library functions, against a daemon run
//! in this process (`daemon::run` with its simulated board at 60x real
//! time, a ground-station endpoint that forwards the board's frames): the
//! experiment records a log that identifies the plant, and the autotune
//! meets the requirements, sets the gains only when its observer confirms,
//! and `restore` puts the old ones back. No binary is spawned.

use std::path::{Path, PathBuf};
use std::time::Duration;

use rovpilot::daemon::{self, BoardSpec, RunConfig};
use rovpilot::gcs_client::Client;
use rovpilot::ident::signal::Signal;
use rovpilot::sitl::board::BoardConfig;
use rovpilot::sitl::Pace;
use rovpilot::tune::ga::GaConfig;
use rovpilot::workflow::autotune::{self, restore, AutotuneSettings, Observer};
use rovpilot::workflow::experiment::{self, ExperimentError, ExperimentSettings, Note, Outcome};
use rovpilot::workflow::identify::{identify, IdentifySettings};

/// A daemon on a thread of its own, stopped and joined when dropped.
struct InProcessDaemon {
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    thread: Option<std::thread::JoinHandle<()>>,
    url: String,
}

impl InProcessDaemon {
    /// `rovpilot run --sitl --speed 60 --plant tf --gyro-noise 0 --gcs
    /// tcpin:127.0.0.1:PORT,board=forward --params DIR/p.parm`.
    fn start(dir: &Path) -> InProcessDaemon {
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        let board = BoardConfig {
            gyro_noise_rad_s: 0.0,
            ..BoardConfig::default()
        };
        let cfg = RunConfig {
            gcs: vec![format!("tcpin:127.0.0.1:{port},board=forward")
                .parse()
                .unwrap()],
            board: BoardSpec::Sitl(Box::new(board), Pace::Times(60.0)),
            params_path: dir.join("p.parm"),
            log_dir: None,
            log_policy: Default::default(),
            status_path: None,
            stats_interval: Duration::from_secs(3600),
            signing_key: None,
            web: None,
        };
        let (tx, rx) = tokio::sync::oneshot::channel::<()>();
        let thread = std::thread::spawn(move || {
            // As `rovpilot run` raises its own: at 60x the board and the hub
            // step 3,000 times a second, which a loaded machine would slow
            // at the normal priority (fewer samples in the experiment's 4 s).
            rovpilot::realtime::raise(rovpilot::realtime::DEFAULT_RT_PRIORITY);
            let rt = tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()
                .unwrap();
            rt.block_on(daemon::run(cfg, async {
                let _ = rx.await;
            }))
            .unwrap();
        });
        let ok = (0..500).any(|_| {
            std::thread::sleep(Duration::from_millis(20));
            std::net::TcpStream::connect(("127.0.0.1", port)).is_ok()
        });
        assert!(ok, "the daemon does not listen on {port}");
        InProcessDaemon {
            stop: Some(tx),
            thread: Some(thread),
            url: format!("tcp:127.0.0.1:{port}"),
        }
    }
}

impl Drop for InProcessDaemon {
    fn drop(&mut self) {
        if let Some(tx) = self.stop.take() {
            let _ = tx.send(());
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rovpilot-workflow-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn prbs(url: &str, seconds: f64) -> ExperimentSettings {
    ExperimentSettings {
        signal: Signal::Prbs,
        period_s: 0.05,
        duration_s: seconds,
        arm: true,
        ..ExperimentSettings::new(url)
    }
}

#[test]
fn experiment_records_a_log_that_identifies_equation_18() {
    let dir = temp_dir("experiment");
    let d = InProcessDaemon::start(&dir);
    // Disarmed and not allowed to arm: refused before anything moves.
    let refused = experiment::experiment(
        &ExperimentSettings {
            arm: false,
            ..prbs(&d.url, 1.0)
        },
        &mut |_| {},
    );
    assert!(
        matches!(refused, Err(ExperimentError::Disarmed)),
        "{refused:?}"
    );
    let mut notes = Vec::new();
    let s = ExperimentSettings {
        tlog: Some(dir.join("client.tlog")),
        ..prbs(&d.url, 4.0)
    };
    let done = experiment::experiment(&s, &mut |n| notes.push(n.clone())).unwrap();
    // The board's frames reach this client: only the start is noted, and
    // the progress once a second (each second's 50th stick tick: 3 in the
    // 4 s, or fewer should the client fall behind its ticks).
    let progress: Vec<f64> = notes
        .iter()
        .filter_map(|n| match n {
            Note::Progress { elapsed_s, .. } => Some(*elapsed_s),
            _ => None,
        })
        .collect();
    notes.retain(|n| !matches!(n, Note::Progress { .. }));
    assert!(
        matches!(
            notes.as_slice(),
            [Note::Started {
                signal: Signal::Prbs,
                ..
            }]
        ),
        "{notes:?}"
    );
    assert!((1..=3).contains(&progress.len()), "{progress:?}");
    assert!(progress.windows(2).all(|w| w[0] < w[1]), "{progress:?}");
    assert!(
        progress.iter().all(|t| *t > 0.5 && *t < 4.0),
        "{progress:?}"
    );
    assert_eq!(done.tlog, s.tlog);
    assert!(done.ticks >= 150, "{done:?}");
    assert!(done
        .to_string()
        .ends_with(&format!("or from {}", dir.join("client.tlog").display())));
    // 4 s at 60x on the board's clock: 240 s of samples.
    let id = identify(&IdentifySettings::new(dir.join("client.tlog"))).unwrap();
    let id = id.identified;
    assert!(id.samples > 9_000, "{}", id.samples);
    let truth = [-1.8211, -0.2589];
    let mut got: Vec<f64> = id.poles.iter().map(|p| p.0).collect();
    got.sort_by(f64::total_cmp);
    for (g, t) in got.iter().zip(truth) {
        assert!((g - t).abs() <= 0.05 * t.abs(), "{:?}", id.poles);
    }
    let dc = 0.01394 / 0.4681;
    assert!((id.dc_gain - dc).abs() <= 0.05 * dc, "{}", id.dc_gain);
}

/// Records what the autotune shows and answers its question.
struct Script {
    answer: bool,
    stages: Vec<String>,
    done: Option<Outcome>,
    asked: Option<(f64, f64)>,
}

impl Observer for Script {
    fn stage(&mut self, line: &str) {
        self.stages.push(line.to_string());
    }
    fn experiment_note(&mut self, _: &Note) {}
    fn experiment_done(&mut self, outcome: &Outcome) {
        self.done = Some(outcome.clone());
    }
    fn confirm(&mut self, kp: f64, ki: f64) -> std::io::Result<bool> {
        self.asked = Some((kp, ki));
        Ok(self.answer)
    }
    fn confirm_set(&mut self, _: &str) -> std::io::Result<bool> {
        Ok(self.answer)
    }
}

fn gains(url: &str) -> (f32, f32) {
    let mut c = Client::connect(url).unwrap();
    (
        c.get_param("YAW_KP").unwrap(),
        c.get_param("YAW_KI").unwrap(),
    )
}

/// A shorter experiment and a smaller GA than the command line's, to keep
/// each run near 15 s (tests/autotune.rs runs the defaults).
fn quick(url: &str, report: PathBuf) -> AutotuneSettings {
    AutotuneSettings {
        ga: GaConfig {
            population: 20,
            max_generations: 40,
            stall_generations: 10,
            ..GaConfig::default()
        },
        ..AutotuneSettings::new(prbs(url, 4.0), report)
    }
}

fn script(answer: bool) -> Script {
    Script {
        answer,
        stages: Vec::new(),
        done: None,
        asked: None,
    }
}

#[test]
fn autotune_meets_the_requirements_and_sets_nothing_when_declined() {
    let dir = temp_dir("autotune-declined");
    let d = InProcessDaemon::start(&dir);
    let mut no = script(false);
    let r = autotune::autotune(&quick(&d.url, dir.join("declined")), &mut no).unwrap();
    assert_eq!(r.set, None);
    assert_eq!(r.previous, (260.0, 70.0));
    assert_eq!(no.asked, Some(r.tuned));
    assert!(no.done.is_some());
    let v = &r.verification;
    assert!(v["tp_s"].as_f64().unwrap() <= 3.0, "{v}");
    assert!(v["overshoot_pct"].as_f64().unwrap() <= 20.0, "{v}");
    assert!(v["ts2_s"].as_f64().unwrap() < 5.0, "{v}");
    assert_eq!(no.stages.last().unwrap(), "5. not set (not confirmed)");
    let report = std::fs::read_to_string(dir.join("declined/report.txt")).unwrap();
    assert_eq!(report, no.stages.join("\n") + "\n");
    for f in [
        "steps.svg",
        "bode.svg",
        "model.plant",
        "report.json",
        "experiment.tlog",
    ] {
        assert!(dir.join("declined").join(f).exists(), "no {f}");
    }
    assert!(!dir.join("declined/restore.parm").exists());
    assert_eq!(gains(&d.url), (260.0, 70.0));
}

#[test]
fn autotune_sets_the_gains_when_confirmed_and_restore_puts_them_back() {
    let dir = temp_dir("autotune-confirmed");
    let d = InProcessDaemon::start(&dir);
    let mut yes = script(true);
    let r = autotune::autotune(&quick(&d.url, dir.join("confirmed")), &mut yes).unwrap();
    let (kp, ki) = r.set.unwrap();
    assert!((kp as f64 - r.tuned.0).abs() < 0.06 && (ki as f64 - r.tuned.1).abs() < 0.006);
    assert_eq!(gains(&d.url), (kp, ki));
    assert!(yes.stages.last().unwrap().starts_with("5. set YAW_KP"));
    let file = r.restore_file.unwrap();
    let mut seen = Vec::new();
    let set = restore(&file, &d.url, &mut |n, v| seen.push((n.to_string(), v))).unwrap();
    assert_eq!(
        set,
        [("YAW_KP".to_string(), 260.0), ("YAW_KI".to_string(), 70.0)]
    );
    assert_eq!(seen, set);
    assert_eq!(gains(&d.url), (260.0, 70.0));
}
