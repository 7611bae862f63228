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
pub fn encoders(
    jobs: usize,
    dir: PathBuf,
) -> (
    mpsc::SyncSender<Job>,
    mpsc::Receiver<std::result::Result<Entry, Failure>>,
) {
    let (send, receive) = mpsc::sync_channel::<Job>(jobs * 2);
    let (done, results) = mpsc::channel();
    let receive = Arc::new(Mutex::new(receive));
    for _ in 0..jobs {
        let (receive, done, dir) = (receive.clone(), done.clone(), dir.clone());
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

/// Sends a finished capture's image to the encoders, or records why there
/// is none.
pub fn deliver(
    done: Result<(RgbImage, f64)>,
    mut entry: Entry,
    work: &mpsc::SyncSender<Job>,
    sent: &mut Vec<String>,
    failures: &mut Vec<Failure>,
) {
    match done {
        Ok((image, ms)) => {
            entry.render_ms = ms;
            let text = metadata(&entry);
            let name = entry.name.clone();
            match work.send((entry, image, text)) {
                Ok(()) => sent.push(name),
                Err(_) => failures.push(Failure {
                    name,
                    error: "the PNG encoders stopped".into(),
                }),
            }
        }
        Err(e) => failures.push(Failure {
            name: entry.name,
            error: e.to_string(),
        }),
    }
}
