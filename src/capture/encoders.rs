//! The PNG encoders of a capture run: threads that encode and write the
//! images the render loop hands them, so the device is not idle meanwhile.

use std::path::PathBuf;
use std::sync::{mpsc, Arc, Mutex};

use image::RgbImage;
use sha2::{Digest, Sha256};

use super::index::{Entry, Failure};
use super::{hex, metadata, png_text};
use crate::error::Result;

/// An image to encode: its entry, pixels and PNG text chunks.
pub type Job = (Entry, RgbImage, Vec<(&'static str, String)>);

/// `jobs` threads that encode and write what is sent to them, each result
/// (the finished entry, or why it failed) coming back on the receiver once
/// the sender is dropped and the work is done.
/// Each finished entry is also added to `finished`, which an interrupted
/// run saves as its index.
pub fn encoders(
    jobs: usize,
    dir: PathBuf,
    finished: Arc<Mutex<Vec<Entry>>>,
) -> (
    mpsc::SyncSender<Job>,
    mpsc::Receiver<std::result::Result<Entry, Failure>>,
) {
    let (send, receive) = mpsc::sync_channel::<Job>(jobs * 2);
    let (done, results) = mpsc::channel();
    let receive = Arc::new(Mutex::new(receive));
    for _ in 0..jobs {
        let (receive, done, dir) = (receive.clone(), done.clone(), dir.clone());
        let finished = finished.clone();
        std::thread::spawn(move || loop {
            let job = match receive.lock() {
                Ok(r) => r.recv(),
                Err(_) => return,
            };
            let Ok((mut entry, image, text)) = job else {
                return;
            };
            let path = dir.join(&entry.name);
            let written = png_text::encode(&image, &text).and_then(|bytes| {
                crate::output::write_atomically(&path, &bytes)?;
                Ok(hex(&Sha256::digest(&bytes)))
            });
            let _ = done.send(match written {
                Ok(hash) => {
                    entry.hash = hash;
                    if let Ok(mut f) = finished.lock() {
                        f.push(entry.clone());
                    }
                    Ok(entry)
                }
                Err(e) => Err(Failure {
                    name: entry.name.clone(),
                    error: e.to_string(),
                }),
            });
        });
    }
    (send, results)
}

/// Where the render loop's results go: each finished image to the
/// encoders (its name kept, to notice one an encoder lost), each failure to
/// the list the index reports.
pub struct Sink {
    work: mpsc::SyncSender<Job>,
    /// Names of the images handed to the encoders.
    pub sent: Vec<String>,
    /// Captures that failed, and why.
    pub failures: Vec<Failure>,
}

impl Sink {
    /// Hands images to `work`, adding failures to `failures`.
    pub fn new(work: mpsc::SyncSender<Job>, failures: Vec<Failure>) -> Sink {
        Sink {
            work,
            sent: Vec::new(),
            failures,
        }
    }

    /// Sends a finished capture's image to the encoders, or records why
    /// there is none.
    pub fn deliver(&mut self, done: Result<(RgbImage, f64)>, mut entry: Entry) {
        match done {
            Ok((image, ms)) => {
                entry.render_ms = ms;
                let text = metadata(&entry);
                let name = entry.name.clone();
                match self.work.send((entry, image, text)) {
                    Ok(()) => self.sent.push(name),
                    Err(_) => self.failures.push(Failure {
                        name,
                        error: "the PNG encoders stopped".into(),
                    }),
                }
            }
            Err(e) => self.failures.push(Failure {
                name: entry.name,
                error: e.to_string(),
            }),
        }
    }

    /// Closes the encoders' queue (they finish what is in it): the names
    /// sent and the failures.
    pub fn close(self) -> (Vec<String>, Vec<Failure>) {
        (self.sent, self.failures)
    }
}
