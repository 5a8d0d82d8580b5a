//! A pseudo-terminal for the simulated board: the board holds the master side,
//! the daemon opens the slave side as a serial port, so the daemon's serial
//! path runs exactly as with hardware. A symlink with a stable name can point
//! at the slave, since its /dev/pts number changes from run to run.

use std::fs::File;
use std::io::{Read, Write};
use std::os::fd::{AsRawFd, FromRawFd, IntoRawFd};
use std::path::{Path, PathBuf};

use nix::fcntl::{fcntl, FcntlArg, FdFlag, OFlag};
use nix::pty::{grantpt, posix_openpt, ptsname_r, unlockpt};
use nix::sys::termios;
use tokio::sync::mpsc;

use super::board::SitlBoard;
use crate::mav::{Frame, Splitter};

/// Why a pseudo-terminal could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum PtyError {
    #[error("creating a pseudo-terminal: {0}")]
    Open(#[from] nix::Error),
    #[error("{path}: {err}")]
    Io { path: PathBuf, err: std::io::Error },
}

/// An open pseudo-terminal pair.
pub struct Pty {
    /// Master side, which the board reads and writes.
    pub master: File,
    /// Slave side, held open in raw mode so nothing is lost or echoed before
    /// the daemon opens it.
    pub slave: File,
    /// Path of the slave device.
    pub slave_path: PathBuf,
}

/// Opens a pty pair in raw mode.
pub fn open_pty() -> Result<Pty, PtyError> {
    let master = posix_openpt(OFlag::O_RDWR | OFlag::O_NOCTTY)?;
    // Not inherited by child processes: a copy of the master in a child would
    // keep the terminal alive after we close it.
    fcntl(master.as_raw_fd(), FcntlArg::F_SETFD(FdFlag::FD_CLOEXEC))?;
    grantpt(&master)?;
    unlockpt(&master)?;
    let slave_path = PathBuf::from(ptsname_r(&master)?);
    let slave = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .open(&slave_path)
        .map_err(|e| PtyError::Io {
            path: slave_path.clone(),
            err: e,
        })?;
    let mut t = termios::tcgetattr(&slave)?;
    termios::cfmakeraw(&mut t);
    termios::tcsetattr(&slave, termios::SetArg::TCSANOW, &t)?;
    // SAFETY: the fd was just created by posix_openpt and is owned by nobody else.
    let master = unsafe { File::from_raw_fd(master.into_raw_fd()) };
    Ok(Pty {
        master,
        slave,
        slave_path,
    })
}

/// Points `link` at `target`, replacing an old link atomically.
pub fn symlink_replace(target: &Path, link: &Path) -> Result<(), PtyError> {
    let tmp = link.with_extension("tmp-link");
    let _ = std::fs::remove_file(&tmp);
    std::os::unix::fs::symlink(target, &tmp)
        .and_then(|_| std::fs::rename(&tmp, link))
        .map_err(|e| PtyError::Io {
            path: link.to_path_buf(),
            err: e,
        })
}

/// Runs `board` on a new pseudo-terminal; prints the slave's path (and makes
/// `link` point at it, when given). Runs until the process ends.
pub async fn run_pty(
    board: SitlBoard,
    link: Option<PathBuf>,
    pace: super::Pace,
) -> Result<(), PtyError> {
    let pty = open_pty()?;
    if let Some(l) = &link {
        symlink_replace(&pty.slave_path, l)?;
        println!(
            "sitl: board on {} (linked from {})",
            pty.slave_path.display(),
            l.display()
        );
    } else {
        println!("sitl: board on {}", pty.slave_path.display());
    }
    let Pty { master, slave, .. } = pty;
    let mut reader = master.try_clone().map_err(|e| PtyError::Io {
        path: "pty master".into(),
        err: e,
    })?;
    let (in_tx, in_rx) = mpsc::channel(crate::link::LINK_QUEUE);
    std::thread::spawn(move || {
        let _keep_slave_open = slave;
        let mut s = Splitter::new();
        let mut buf = [0u8; 4096];
        loop {
            match reader.read(&mut buf) {
                Ok(0) => std::thread::sleep(std::time::Duration::from_millis(20)),
                Ok(n) => {
                    let mut frames = Vec::new();
                    s.push(&buf[..n], |f| frames.push(f));
                    for f in frames {
                        if in_tx.blocking_send(f).is_err() {
                            return;
                        }
                    }
                }
                // EIO while no one else has the slave open: wait for the daemon.
                Err(_) => std::thread::sleep(std::time::Duration::from_millis(20)),
            }
        }
    });
    // Bounded: while no one reads the slave, new samples are dropped rather
    // than piling up.
    let (out_tx, out_rx) = std::sync::mpsc::sync_channel::<Frame>(64);
    let mut writer = master;
    std::thread::spawn(move || {
        while let Ok(f) = out_rx.recv() {
            if writer.write_all(f.bytes()).is_err() {
                return;
            }
        }
    });
    super::run_paced(
        board,
        in_rx,
        move |f| {
            let _ = out_tx.try_send(f);
        },
        pace,
        false,
    )
    .await;
    Ok(())
}
