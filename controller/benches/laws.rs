//! One update of each law at its paper's joint count (state near the
//! reference, so every branch a steady run takes is exercised).

#![allow(missing_docs)] // criterion_main! defines an undocumented main

use std::hint::black_box;

use controller::law::Law;
use controller::reference::{Reference, ReferenceSpec};
use controller::spec::{Context, ControllerSpec};
use criterion::{Criterion, criterion_group, criterion_main};
use plant::Vector;
use plant::config::{ModelName, RobotSpec};

fn bench<const N: usize>(c: &mut Criterion, name: &str, spec: ControllerSpec, model: ModelName, reference: ReferenceSpec) {
    let robot = RobotSpec::named(model);
    let mut law: Box<dyn Law<N>> = spec.build(Context { nominal: robot.build::<N>().unwrap(), dt: 1e-3, seed: 1 });
    let r = Reference::<N>::new(&reference, &robot, None).unwrap();
    let mut t = 1.0;
    c.bench_function(&format!("law_update/{name}"), |b| {
        b.iter(|| {
            t += 1e-3;
            let p = r.at(t);
            let q = p.q + Vector::<N>::repeat(1e-4);
            black_box(law.update(t, &q, &p.qd, &p))
        })
    });
}

#[allow(clippy::approx_constant)] // the papers print π/2 as 1.5708
fn laws(c: &mut Criterion) {
    let sine4 = ReferenceSpec::Sine {
        offset: [0.0, 0.5, 0.0, -1.2].into(),
        amplitude: [0.5, 0.3, 0.5, 0.4].into(),
        omega: 0.5.into(),
        phase: 0.0.into(),
    };
    let sine2 = ReferenceSpec::Sine { offset: 0.0.into(), amplitude: 1.0.into(), omega: 1.0.into(), phase: [0.0, 1.57].into() };
    let cos3 = ReferenceSpec::Sine { offset: (-1.0).into(), amplitude: 1.0.into(), omega: 0.628.into(), phase: 1.5708.into() };
    use ControllerSpec as C;
    bench::<3>(c, "fnn_ppcm", C::FnnPpcm(Default::default()), ModelName::Elbow3, ReferenceSpec::spec000());
    bench::<3>(c, "smc", C::Smc(Default::default()), ModelName::Elbow3, ReferenceSpec::spec000());
    bench::<3>(c, "ft_smc", C::FtSmc(Default::default()), ModelName::Elbow3, ReferenceSpec::spec000());
    bench::<4>(c, "pt_ntsmc", C::PtNtsmc(Default::default()), ModelName::Srs4, sine4.clone());
    bench::<4>(c, "nn_ntsmc", C::NnNtsmc(Default::default()), ModelName::Srs4, sine4);
    bench::<2>(c, "aftsmc_wnn", C::AftsmcWnn(Default::default()), ModelName::Planar2, sine2);
    bench::<3>(c, "ctc", C::Ctc(Default::default()), ModelName::Puma560, cos3.clone());
    bench::<3>(c, "cafntsm_ftc", C::CafntsmFtc(Default::default()), ModelName::Puma560, cos3.clone());
    bench::<3>(c, "anftsmc", C::Anftsmc(Default::default()), ModelName::Puma560, cos3.clone());
    bench::<3>(c, "li_fixed_time", C::LiFixedTime(Default::default()), ModelName::Puma560, cos3);
    let smfat = controller::smfat::SmfatGains(controller::smfat::MfatGains::smfat());
    bench::<3>(c, "smfat", C::Smfat(smfat), ModelName::Exo3, ReferenceSpec::spec004());
    bench::<3>(c, "fat", C::Fat(Default::default()), ModelName::Exo3, ReferenceSpec::spec004());
    bench::<3>(c, "dintsmc", C::Dintsmc(Default::default()), ModelName::Exo3, ReferenceSpec::spec004());
}

criterion_group!(benches, laws);
criterion_main!(benches);
