//! `contrib/slurm/render.sbatch` against a real Slurm: a single-node cluster (munged,
//! slurmctld and slurmd, all on 127.0.0.1, from a config written under a temporary folder)
//! runs the six-job acceptance manifest as a 4-task array with `sbatch --wait`; its frames
//! are byte-identical to one `marionette batch` process. The daemons are stopped by their
//! PIDs when the test ends, passing or failing (`Cluster`'s Drop).
//!
//! Skips, saying so, when Slurm or munge is not installed (`make deps` installs them) or when
//! not run as root (slurmd must be root to start jobs).

mod common;

use std::io::Read;
use std::net::TcpListener;
use std::os::unix::fs::{OpenOptionsExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant, SystemTime};

use common::batch::{SIX_JOBS, assert_same_frames, run_batch, six_jobs};

const NODE: &str = "marionette-node";

/// A program on the PATH or in the sbin folders (which a non-login root shell may not list).
fn find(program: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH").unwrap_or_default();
    std::env::split_paths(&path)
        .chain(["/usr/sbin", "/sbin", "/usr/bin"].map(PathBuf::from))
        .map(|dir| dir.join(program))
        .find(|p| p.is_file())
}

fn is_root() -> bool {
    // The owner of /proc/self is the process's user.
    std::fs::metadata("/proc/self").is_ok_and(|m| std::os::unix::fs::MetadataExt::uid(&m) == 0)
}

/// Two different ports nobody listens on now, on loopback (both held until both are known).
fn free_ports() -> (u16, u16) {
    let bind = || TcpListener::bind("127.0.0.1:0").expect("bind a loopback port");
    let (a, b) = (bind(), bind());
    (
        a.local_addr().unwrap().port(),
        b.local_addr().unwrap().port(),
    )
}

/// The running daemons, stopped by PID (SIGTERM, then SIGKILL after 10 s) in reverse order of
/// starting when dropped, whether the test passed or panicked.
struct Cluster {
    dir: PathBuf,
    conf: PathBuf,
    daemons: Vec<(&'static str, Child)>,
}

impl Cluster {
    fn start(&mut self, name: &'static str, mut command: Command) {
        let log = std::fs::File::create(self.dir.join(format!("{name}.out"))).unwrap();
        let child = command
            .stdin(Stdio::null())
            .stdout(log.try_clone().unwrap())
            .stderr(log)
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {name}: {e}"));
        self.daemons.push((name, child));
    }

    fn client(&self, program: &Path) -> Command {
        let mut command = Command::new(program);
        command.env("SLURM_CONF", &self.conf);
        command
    }

    /// The last lines of every daemon's log, for a failure message.
    fn logs(&self) -> String {
        let mut text = String::new();
        for name in [
            "munged.out",
            "slurmctld.out",
            "slurmd.out",
            "slurmctld.log",
            "slurmd.log",
        ] {
            let body = std::fs::read_to_string(self.dir.join(name)).unwrap_or_default();
            let tail: Vec<&str> = body.lines().rev().take(15).collect();
            text += &format!("--- {name}\n");
            for line in tail.into_iter().rev() {
                text += line;
                text += "\n";
            }
        }
        text
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        while let Some((name, mut child)) = self.daemons.pop() {
            // SIGTERM lets a daemon stop cleanly; without a `kill` program, SIGKILL at once.
            let asked = Command::new("kill")
                .arg("-TERM")
                .arg(child.id().to_string())
                .status()
                .is_ok_and(|s| s.success());
            let wait = if asked { 10 } else { 0 };
            let deadline = Instant::now() + Duration::from_secs(wait);
            while child.try_wait().ok().flatten().is_none() && Instant::now() < deadline {
                std::thread::sleep(Duration::from_millis(50));
            }
            if child.try_wait().ok().flatten().is_none() {
                common::note(&format!(
                    "{name} ignored SIGTERM; killing pid {}",
                    child.id()
                ));
                let _ = child.kill();
                let _ = child.wait();
            }
        }
        if std::thread::panicking() {
            common::note(&format!("Slurm's logs are kept in {}", self.dir.display()));
        } else {
            let _ = std::fs::remove_dir_all(&self.dir);
        }
    }
}

fn slurm_conf(dir: &Path, ctld_port: u16, slurmd_port: u16, cpus: usize) -> String {
    let d = dir.display();
    format!(
        "# Written by tests/batch_slurm.rs: one node, loopback only, everything under {d}.
ClusterName=marionette-test
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort={ctld_port}
SlurmdPort={slurmd_port}
# Bind to 127.0.0.1 (the node's and the controller's address), not to every interface.
CommunicationParameters=NoInAddrAny,NoCtldInAddrAny
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket={d}/munge.socket
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
StateSaveLocation={d}/state
SlurmdSpoolDir={d}/spool
SlurmctldPidFile={d}/slurmctld.pid
SlurmdPidFile={d}/slurmd.pid
SlurmctldLogFile={d}/slurmctld.log
SlurmdLogFile={d}/slurmd.log
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
NodeName={NODE} NodeAddr=127.0.0.1 NodeHostname=localhost CPUs={cpus} State=UNKNOWN
PartitionName=marionette Nodes={NODE} Default=YES MaxTime=INFINITE State=UP
"
    )
}

/// The temporary folder, a munge key of its own, munged, slurmctld and slurmd; returns once
/// the node is idle.
fn start_cluster(programs: &Programs) -> Cluster {
    let dir = std::env::temp_dir().join(format!("marionette-slurm-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("state")).unwrap();
    std::fs::create_dir_all(dir.join("spool")).unwrap();
    // munged wants its socket's folder searchable by everyone, and writable by its owner only.
    std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o755)).unwrap();
    let mut key = vec![0u8; 1024];
    std::fs::File::open("/dev/urandom")
        .and_then(|mut f| f.read_exact(&mut key))
        .expect("random bytes for the munge key");
    std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .mode(0o400)
        .open(dir.join("munge.key"))
        .and_then(|mut f| std::io::Write::write_all(&mut f, &key))
        .expect("write the munge key");
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    let conf = dir.join("slurm.conf");
    let (ctld_port, slurmd_port) = free_ports();
    std::fs::write(&conf, slurm_conf(&dir, ctld_port, slurmd_port, cpus)).unwrap();
    let mut cluster = Cluster {
        dir: dir.clone(),
        conf: conf.clone(),
        daemons: Vec::new(),
    };
    let mut munged = Command::new(&programs.munged);
    munged
        .arg("--foreground")
        .arg(format!("--key-file={}", dir.join("munge.key").display()))
        .arg(format!("--socket={}", dir.join("munge.socket").display()))
        .arg(format!("--pid-file={}", dir.join("munged.pid").display()))
        .arg(format!("--seed-file={}", dir.join("munged.seed").display()))
        .arg(format!("--log-file={}", dir.join("munged.log").display()));
    cluster.start("munged", munged);
    wait_until(&cluster, "munged's socket", Duration::from_secs(20), || {
        dir.join("munge.socket").exists()
    });
    let mut slurmctld = Command::new(&programs.slurmctld);
    slurmctld.arg("-D").arg("-i").arg("-f").arg(&conf);
    cluster.start("slurmctld", slurmctld);
    let mut slurmd = Command::new(&programs.slurmd);
    slurmd.arg("-D").arg("-f").arg(&conf).arg("-N").arg(NODE);
    cluster.start("slurmd", slurmd);
    let sinfo = programs.sinfo.clone();
    wait_until(
        &cluster,
        "the node to be idle",
        Duration::from_secs(90),
        || {
            cluster
                .client(&sinfo)
                .args(["-h", "-o", "%T"])
                .output()
                .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "idle")
        },
    );
    cluster
}

fn wait_until(cluster: &Cluster, what: &str, limit: Duration, ready: impl Fn() -> bool) {
    let started = Instant::now();
    while !ready() {
        if started.elapsed() > limit {
            panic!("timed out waiting for {what}\n{}", cluster.logs());
        }
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// The TCP ports listening on other addresses than 127.0.0.1, from /proc/net/tcp{,6}: the
/// ones of `ports` must not be among them.
fn listening_beyond_loopback(ports: &[u16]) -> Vec<String> {
    let mut found = Vec::new();
    for table in ["/proc/net/tcp", "/proc/net/tcp6"] {
        let text = std::fs::read_to_string(table).unwrap_or_default();
        for line in text.lines().skip(1) {
            let fields: Vec<&str> = line.split_whitespace().collect();
            // local_address is ADDR:PORT in hex; state 0A is LISTEN.
            let (Some(local), Some("0A")) = (fields.get(1), fields.get(3).copied()) else {
                continue;
            };
            let Some((addr, port)) = local.split_once(':') else {
                continue;
            };
            let port = u16::from_str_radix(port, 16).unwrap_or(0);
            let loopback = addr == "0100007F" || addr == "00000000000000000000000001000000";
            if ports.contains(&port) && !loopback {
                found.push(format!("{table}: {local}"));
            }
        }
    }
    found
}

struct Programs {
    munged: PathBuf,
    slurmctld: PathBuf,
    slurmd: PathBuf,
    sbatch: PathBuf,
    sinfo: PathBuf,
}

fn programs() -> Result<Programs, String> {
    let get = |name: &str| find(name).ok_or_else(|| format!("{name} not found"));
    Ok(Programs {
        munged: get("munged")?,
        slurmctld: get("slurmctld")?,
        slurmd: get("slurmd")?,
        sbatch: get("sbatch")?,
        sinfo: get("sinfo")?,
    })
}

/// The newest modification time of the frames under `root`.
fn last_frame_written(root: &Path) -> SystemTime {
    let mut newest = SystemTime::UNIX_EPOCH;
    for job in SIX_JOBS {
        for entry in std::fs::read_dir(root.join(job)).unwrap().flatten() {
            if entry.file_name().to_string_lossy().starts_with("frame_") {
                newest = newest.max(entry.metadata().unwrap().modified().unwrap());
            }
        }
    }
    newest
}

fn seconds_between(a: SystemTime, b: SystemTime) -> f64 {
    b.duration_since(a).map_or(0.0, |d| d.as_secs_f64())
}

#[test]
fn a_four_task_slurm_array_renders_the_bytes_of_one_process() {
    let data = require_shared_data!();
    let programs = match programs() {
        Ok(p) => p,
        Err(why) => {
            common::note(&format!(
                "SKIPPED a_four_task_slurm_array_renders_the_bytes_of_one_process: {why} (`make deps` installs slurm-wlm and munge)"
            ));
            return;
        }
    };
    if !is_root() {
        common::note(
            "SKIPPED a_four_task_slurm_array_renders_the_bytes_of_one_process: slurmd needs root (CI runs as root)",
        );
        return;
    }
    let cluster = start_cluster(&programs);
    let conf = std::fs::read_to_string(&cluster.conf).unwrap();
    let ports: Vec<u16> = conf
        .lines()
        .filter(|l| l.starts_with("SlurmctldPort=") || l.starts_with("SlurmdPort="))
        .filter_map(|l| l.split_once('=')?.1.parse().ok())
        .collect();
    assert_eq!(ports.len(), 2);
    let exposed = listening_beyond_loopback(&ports);
    assert!(
        exposed.is_empty(),
        "Slurm listens beyond loopback: {exposed:?}"
    );

    let manifest = cluster.dir.join("jobs.toml");
    std::fs::write(&manifest, six_jobs(&data, "slurm", "")).unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("contrib/slurm/render.sbatch");
    let submitted = SystemTime::now();
    let clock = Instant::now();
    let mut sbatch = cluster
        .client(&programs.sbatch)
        .arg("--wait")
        .arg("--array=0-3")
        .arg(format!("--chdir={}", cluster.dir.display()))
        .arg(format!("--output={}/task-%a.log", cluster.dir.display()))
        .arg(&script)
        .arg(&manifest)
        .env("MARIONETTE", env!("CARGO_BIN_EXE_marionette"))
        .env("MARIONETTE_VALIDATION", "1")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run sbatch");
    let deadline = Instant::now() + Duration::from_secs(300);
    while sbatch.try_wait().unwrap().is_none() {
        if Instant::now() > deadline {
            let _ = sbatch.kill();
            panic!("sbatch --wait took over 5 minutes\n{}", cluster.logs());
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    let sbatch_seconds = clock.elapsed().as_secs_f64();
    let output = sbatch.wait_with_output().unwrap();
    let mut tasks = String::new();
    for k in 0..4 {
        let log = std::fs::read_to_string(cluster.dir.join(format!("task-{k}.log")))
            .unwrap_or_else(|e| format!("(no log: {e})"));
        tasks += &format!("--- task {k}\n{log}");
    }
    assert!(
        output.status.success(),
        "sbatch failed: {}\n{tasks}\n{}",
        String::from_utf8_lossy(&output.stderr),
        cluster.logs()
    );
    for k in 0..4 {
        assert!(
            tasks.contains(&format!(
                "batch: shard {k}/4 (from SLURM_ARRAY_TASK_ID={k} of SLURM_ARRAY_TASK_COUNT=4)"
            )),
            "{tasks}"
        );
    }
    let slurm_out = cluster.dir.join("slurm");
    let slurm_seconds = seconds_between(submitted, last_frame_written(&slurm_out));

    // The same jobs in one process, on the same machine, just after.
    std::fs::write(&manifest, six_jobs(&data, "one", "")).unwrap();
    let started = SystemTime::now();
    let clock = Instant::now();
    run_batch(&manifest, &[]);
    let one_seconds = clock.elapsed().as_secs_f64();
    let one_out = cluster.dir.join("one");
    let one_to_last = seconds_between(started, last_frame_written(&one_out));
    assert_same_frames(&one_out, &slurm_out, "the Slurm array");
    common::note(&format!(
        "slurm: sbatch to the last frame {slurm_seconds:.2} s for the 4-task array (sbatch --wait returned after {sbatch_seconds:.2} s); \
         one process: start to the last frame {one_to_last:.2} s ({one_seconds:.2} s to exit)"
    ));
    drop(cluster);
}
