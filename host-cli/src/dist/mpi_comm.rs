//! MPI as the transport (`--features mpi`): point-to-point with immediate sends and
//! blocking receives (MPI keeps the order of messages between two ranks), collectives for
//! the rest.

use super::Comm;
use mpi::datatype::PartitionMut;
use mpi::traits::*;
use mpi::Count;

/// The world communicator (MPI is finalised when this is dropped).
pub struct MpiComm {
    world: mpi::topology::SimpleCommunicator,
    _universe: mpi::environment::Universe,
}

impl MpiComm {
    /// Initialise MPI (`None` if it was already initialised or failed).
    pub fn init() -> Option<MpiComm> {
        let u = mpi::initialize()?;
        Some(MpiComm {
            world: u.world(),
            _universe: u,
        })
    }
}

fn displs(counts: &[Count]) -> Vec<Count> {
    counts
        .iter()
        .scan(0, |a, &c| {
            let d = *a;
            *a += c;
            Some(d)
        })
        .collect()
}

fn split(buf: Vec<f64>, counts: &[Count]) -> Vec<Vec<f64>> {
    let mut out = Vec::with_capacity(counts.len());
    let mut at = 0usize;
    for &c in counts {
        out.push(buf[at..at + c as usize].to_vec());
        at += c as usize;
    }
    out
}

impl Comm for MpiComm {
    fn rank(&self) -> usize {
        self.world.rank() as usize
    }
    fn size(&self) -> usize {
        self.world.size() as usize
    }
    fn local_ranks(&self) -> usize {
        ["OMPI_COMM_WORLD_LOCAL_SIZE", "MPI_LOCALNRANKS"]
            .iter()
            .find_map(|v| std::env::var(v).ok()?.parse().ok())
            .unwrap_or(1)
    }
    fn exchange(&self, sends: &[(usize, &[f64])], recvs: &mut [(usize, &mut [f64])]) {
        mpi::request::scope(|sc| {
            let reqs: Vec<_> = sends
                .iter()
                .map(|(to, v)| {
                    self.world
                        .process_at_rank(*to as i32)
                        .immediate_send(sc, *v)
                })
                .collect();
            for (from, buf) in recvs.iter_mut() {
                self.world
                    .process_at_rank(*from as i32)
                    .receive_into(&mut **buf);
            }
            for r in reqs {
                r.wait();
            }
        });
    }
    fn allgather(&self, mine: &[f64]) -> Vec<Vec<f64>> {
        let n = mine.len() as Count;
        let mut counts = vec![0 as Count; self.size()];
        self.world.all_gather_into(&n, &mut counts[..]);
        let d = displs(&counts);
        let total: usize = counts.iter().map(|&c| c as usize).sum();
        let mut buf = vec![0.0f64; total];
        {
            let mut p = PartitionMut::new(&mut buf[..], &counts[..], &d[..]);
            self.world.all_gather_varcount_into(mine, &mut p);
        }
        split(buf, &counts)
    }
    fn gather(&self, mine: &[f64]) -> Vec<Vec<f64>> {
        let root = self.world.process_at_rank(0);
        let n = mine.len() as Count;
        if self.world.rank() != 0 {
            root.gather_into(&n);
            root.gather_varcount_into(mine);
            return Vec::new();
        }
        let mut counts = vec![0 as Count; self.size()];
        root.gather_into_root(&n, &mut counts[..]);
        let d = displs(&counts);
        let total: usize = counts.iter().map(|&c| c as usize).sum();
        let mut buf = vec![0.0f64; total];
        {
            let mut p = PartitionMut::new(&mut buf[..], &counts[..], &d[..]);
            root.gather_varcount_into_root(mine, &mut p);
        }
        split(buf, &counts)
    }
}
