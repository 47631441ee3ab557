//! The thread that owns a cell's world. The kernel is allocation-free and builds a world only
//! in place, into memory its caller provides (`World::new_in_place_with_cell`, which returns a
//! `&mut World` borrowed from that memory). A cell must keep its world between calls, so its
//! world lives in the frame of a thread of its own: the thread allocates the slot
//! (`Box<MaybeUninit<World>>`), builds the world in it, keeps the `&mut World` the kernel
//! returned, and runs on it the commands the cell sends, one at a time, in the order sent. No
//! `unsafe` is needed: the world is only ever reached through that reference.
//!
//! The thread ends when the cell is dropped (its command channel closes); a panic on it (a bug:
//! the kernel and the host never panic on any input) is raised again in the caller.

use std::sync::mpsc::{self, Receiver, Sender};
use std::thread::JoinHandle;

use dimdem_core::{Backend, Real, World};

use super::driven::Driven;
use crate::error::InputError;
use crate::run::{build_world, Job, RUN_STACK};
use crate::shim::Shim;

/// What the cell asks of its world: run on the thread, with the world and its event shim.
type Command = Box<dyn FnOnce(&mut dyn Driven, &mut Shim) + Send>;

/// A world on a thread of its own, reached by commands.
pub(crate) struct WorldThread {
    commands: Option<Sender<Command>>,
    thread: Option<JoinHandle<()>>,
}

/// The world of `job` (its particles, or its checkpoint's state) on a new thread, the events
/// counted from `shim`; `job` comes back with its particles taken out (the world holds them).
pub(crate) fn spawn<R: Real, const N: usize, const P: usize, B: Backend<R>, const PR: usize>(
    job: Job,
    shim: Shim,
) -> Result<(WorldThread, Job), InputError> {
    let (commands, inbox) = mpsc::channel::<Command>();
    let (built_tx, built) = mpsc::sync_channel(1);
    let thread = std::thread::Builder::new()
        .name("dimdem-cell".into())
        .stack_size(RUN_STACK)
        .spawn(move || {
            let mut slot = Box::<World<R, N, P, B, PR>>::new_uninit();
            let mut job = job;
            match build_world(&job, &mut slot) {
                Ok(world) => {
                    job.particles = Vec::new();
                    if built_tx.send(Ok(job)).is_ok() {
                        serve(world, shim, inbox);
                    }
                }
                Err(e) => drop(built_tx.send(Err(e))),
            }
        })
        .map_err(|e| InputError::new(format!("cannot start the cell's thread: {e}")))?;
    match built.recv() {
        Ok(job) => Ok((WorldThread { commands: Some(commands), thread: Some(thread) }, job?)),
        // it panicked building the world: raised again here
        Err(_) => match thread.join() {
            Err(panic) => std::panic::resume_unwind(panic),
            Ok(()) => Err(InputError::new("the cell's thread stopped before building its world")),
        },
    }
}

/// Runs the commands of `inbox` on `world` until the cell is dropped.
fn serve(world: &mut dyn Driven, mut shim: Shim, inbox: Receiver<Command>) {
    for command in inbox {
        command(world, &mut shim);
    }
}

impl WorldThread {
    /// `f` run on the world and its shim, its value returned. The thread stops only by a
    /// panic on it (a bug, printed where it happened), which is raised here as a panic too.
    pub(super) fn with<T: Send + 'static>(
        &self,
        f: impl FnOnce(&mut dyn Driven, &mut Shim) -> T + Send + 'static,
    ) -> T {
        let (reply, answer) = mpsc::sync_channel(1);
        let command: Command = Box::new(move |w, s| drop(reply.send(f(w, s))));
        if let Some(c) = &self.commands {
            drop(c.send(command));
        }
        match answer.recv() {
            Ok(v) => v,
            Err(_) => panic!("the cell's thread has stopped: it panicked on an earlier call"),
        }
    }
}

impl Drop for WorldThread {
    fn drop(&mut self) {
        self.commands = None;
        if let Some(t) = self.thread.take() {
            // its panic, if any, was a bug already raised in the caller or not seen at all;
            // a drop does not raise it again
            drop(t.join());
        }
    }
}
