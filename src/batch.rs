//! N vehicles over one contiguous state array, stepped in one call, optionally on several threads.
//!
//! Stepping one vehicle is the N = 1 case of this code. Every vehicle is advanced by the same
//! [`Model::step`], so the result is bitwise independent of N and of the thread count.

use rayon::prelude::*;

use crate::model::{Inputs, Model, State, N_INPUTS};
use crate::params::{Error, Params};

/// Vehicles at or above this count per call are split across the worker threads.
pub const PARALLEL_MIN: usize = 64;

/// Chunks handed out per worker thread in one parallel call.
const CHUNKS_PER_THREAD: usize = 8;
/// Fewest items in one chunk.
const MIN_CHUNK: usize = 16;

/// A pool of worker threads, or none (the caller's thread does the work).
pub struct Workers {
    pool: Option<rayon::ThreadPool>,
    threads: usize,
}

impl Workers {
    /// `threads` = 1 steps on the calling thread; more builds a dedicated pool once.
    pub fn new(threads: usize) -> Result<Self, Error> {
        if threads == 0 || threads > 256 {
            return Err(Error::invalid("num_threads", threads, "must be in 1..=256"));
        }
        let pool = if threads > 1 {
            Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .map_err(|e| Error::invalid("num_threads", threads, format!("thread pool failed: {e}")))?,
            )
        } else {
            None
        };
        Ok(Workers { pool, threads })
    }

    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Runs `f` on every (item, extra) pair, in parallel when there is a pool and enough items.
    pub fn for_each<A, B, F>(&self, a: &mut [A], b: &[B], f: F)
    where
        A: Send,
        B: Sync,
        F: Fn(&mut A, &B) + Sync + Send,
    {
        match &self.pool {
            Some(pool) if a.len() >= PARALLEL_MIN => {
                // Several chunks per thread, so that work stealing evens out a core slowed by
                // other load (each item is independent, so the split never changes a result).
                let chunk = a.len().div_ceil(self.threads * CHUNKS_PER_THREAD).max(MIN_CHUNK);
                pool.install(|| {
                    a.par_chunks_mut(chunk).zip(b.par_chunks(chunk)).for_each(|(ca, cb)| {
                        for (x, y) in ca.iter_mut().zip(cb) {
                            f(x, y)
                        }
                    })
                });
            }
            _ => {
                for (x, y) in a.iter_mut().zip(b) {
                    f(x, y)
                }
            }
        }
    }
}

/// N vehicles sharing one set of parameters.
pub struct Batch {
    model: Model,
    states: Vec<State>,
    inputs: Vec<Inputs>,
    time: f64,
    workers: Workers,
}

impl Batch {
    pub fn new(params: Params, n: usize, threads: usize) -> Result<Self, Error> {
        if n == 0 {
            return Err(Error::invalid("num_vehicles", n, "must be >= 1"));
        }
        Ok(Batch {
            model: Model::new(params)?,
            states: vec![crate::model::rest_state(); n],
            inputs: vec![[0.0; N_INPUTS]; n],
            time: 0.0,
            workers: Workers::new(threads)?,
        })
    }

    pub fn model(&self) -> &Model {
        &self.model
    }

    pub fn len(&self) -> usize {
        self.states.len()
    }

    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }

    pub fn states(&self) -> &[State] {
        &self.states
    }

    pub fn states_mut(&mut self) -> &mut [State] {
        &mut self.states
    }

    /// The last commands given to each vehicle, after saturation to the motor ranges.
    pub fn inputs(&self) -> &[Inputs] {
        &self.inputs
    }

    /// Simulated time since construction or the last [`Batch::set_time`] [s].
    pub fn time(&self) -> f64 {
        self.time
    }

    pub fn set_time(&mut self, t: f64) {
        self.time = t;
    }

    pub fn threads(&self) -> usize {
        self.workers.threads()
    }

    /// Advances every vehicle `n` physics steps holding its commands (one row of `u` per vehicle).
    /// `u` is a flat slice of N × 8 rates [rad/s].
    pub fn step(&mut self, u: &[f64], n: usize) -> Result<(), Error> {
        let expected = self.states.len() * N_INPUTS;
        if u.len() != expected {
            return Err(Error::invalid(
                "inputs",
                format!("{} values", u.len()),
                format!("need {expected} (N x 8)"),
            ));
        }
        for (dst, src) in self.inputs.iter_mut().zip(u.chunks_exact(N_INPUTS)) {
            dst.copy_from_slice(src);
            *dst = self.model.saturate(dst);
        }
        let model = &self.model;
        self.workers
            .for_each(&mut self.states, &self.inputs, |y, u| model.step(y, u, n));
        self.time += n as f64 * self.model.params().dt;
        Ok(())
    }
}
