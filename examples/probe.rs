use flexlink::beam::BeamSpec;
use flexlink::chain::{ChainParams, RapierChain};
fn main() {
    for n in [1usize, 4, 8] {
        let model = BeamSpec::default_device(n).build().unwrap();
        for (dt, it, beta) in [(1e-3, 2, 0.5), (1e-3, 2, 1.0), (1e-4, 2, 0.5), (1e-3, 8, 0.5)] {
            let p = ChainParams { dt_secs: dt, solver_iterations: it, spring_theta: beta, clamped: false };
            let mut chain = RapierChain::new(&model, p).unwrap();
            let mut work = 0.0;
            let mut work2 = 0.0;
            let steps = (0.02 / dt).round() as usize;
            for _ in 0..steps {
                let before = chain.state().q[0];
                let v0 = chain.state().qd[0];
                chain.step(0.02);
                work += 0.02 * (chain.state().q[0] - before);
                work2 += 0.02 * 0.5 * (v0 + chain.state().qd[0]) * dt;
            }
            let e = chain.energy_j();
            let ke = chain.planar().kinetic_energy_j(&chain.state().q, &chain.state().qd);
            println!("N={n} dt={dt} it={it} b={beta}: E/W={:.5} E/W2={:.5} ke/E={:.4}", e / work, e / work2, ke / e);
        }
    }
}
