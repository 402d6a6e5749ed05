//! The boundary on its own, against hand-computed values and the laws of
//! its draws: sampling instants and link arrivals (uniform jitter, FIFO),
//! live clears, the longest delay, which faults act, the drive's fault
//! composition, the sensor faults, the link's latency and drops, the
//! actuation and the instants at which actuator faults switch.

use bus::{Command, Header, MAX_DOF, Sensors, Time};
use supervisor::boundary::{Boundary, Link, Links, Sampler};
use supervisor::faults::{FaultSpec, Target};
use supervisor::units::Secs;

const MS: Time = 1_000_000;

fn fault(target: Target, joint: Option<usize>, start: f64, end: Option<f64>) -> FaultSpec {
    let mut f = FaultSpec::new(target);
    f.joint = joint;
    f.start = Some(start);
    f.end = end;
    f
}

fn boundary(faults: Vec<FaultSpec>, dof: usize) -> Boundary {
    Boundary::new(faults, 0, Sampler::new(MS, 0, 1), 5, dof, 7)
}

fn sensors(step: u64, q: &[f64]) -> Sensors {
    let mut s = Sensors { h: Header::new(0, step, step as Time * MS), dof: q.len() as u32, ..Default::default() };
    s.q[..q.len()].copy_from_slice(q);
    for (j, v) in s.qd[..q.len()].iter_mut().enumerate() {
        *v = 10.0 + j as f64;
    }
    s
}

fn command(step: u64, tau: &[f64]) -> Command {
    let mut c = Command { h: Header::new(7, step, step as Time * MS), dof: tau.len() as u32, ..Default::default() };
    c.tau[..tau.len()].copy_from_slice(tau);
    c
}

/// Mean and standard deviation.
fn stats(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    (m, (x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (n - 1.0)).sqrt())
}

/// A uniform draw on [0, w) has mean w/2 and standard deviation w/√12;
/// the mean of n draws is within 5 of its standard errors w/√(12 n).
fn assert_uniform(what: &str, offsets: &[f64], w: f64) {
    assert!(offsets.iter().all(|&o| (0.0..w).contains(&o)), "{what}: an offset outside [0, {w})");
    let (m, s) = stats(offsets);
    let se = w / (12.0 * offsets.len() as f64).sqrt();
    assert!((m - w / 2.0).abs() < 5.0 * se, "{what}: mean {m} for {}", w / 2.0);
    assert!((s - w / 12f64.sqrt()).abs() < 0.05 * w / 12f64.sqrt(), "{what}: sd {s}");
}

#[test]
fn sampling_instants_are_the_grid_plus_a_uniform_jitter() {
    let mut s = Sampler::new(MS, 0, 3);
    for k in 0..20 {
        assert_eq!(s.instant(k), k as Time * MS, "no jitter: on the grid");
    }
    let j = 400_000;
    let mut s = Sampler::new(MS, j, 3);
    assert_eq!(s.instant(0), 0, "s_0 = 0");
    let offsets: Vec<f64> = (1..20_000u64).map(|k| (s.instant(k) - k as Time * MS) as f64).collect();
    assert_uniform("sampler", &offsets, j as f64);
}

#[test]
fn a_link_adds_its_latency_and_a_uniform_jitter_and_keeps_the_order() {
    let mut l = Link::new(3 * MS, 0, 1, 1);
    assert_eq!(l.max_delay(), 3 * MS);
    for k in 0..10 {
        assert_eq!(l.arrival(k * MS), k * MS + 3 * MS);
    }
    // Jitter below the period: each message keeps its own delay.
    let mut l = Link::new(2 * MS, MS / 2, 9, 4);
    assert_eq!(l.max_delay(), 2 * MS + MS / 2);
    let offsets: Vec<f64> = (0..20_000).map(|k| (l.arrival(k * MS) - k * MS - 2 * MS) as f64).collect();
    assert_uniform("link", &offsets, (MS / 2) as f64);
    // Jitter of ten periods: a message waits for the one before it.
    let mut l = Link::new(0, 10 * MS, 9, 4);
    let mut last = Time::MIN;
    let mut waited = 0;
    for k in 0..2000 {
        let at = l.arrival(k * MS);
        assert!(at >= last && at >= k * MS && at < k * MS + 10 * MS, "step {k}: {at}");
        waited += (at == last) as u32;
        last = at;
    }
    assert!(waited > 100, "in order: {waited} messages waited");
}

#[test]
fn live_faults_get_the_next_index() {
    let mut b = boundary(vec![fault(Target::Actuator, None, 0.0, None); 2], 2);
    assert_eq!(b.add(fault(Target::Sensor, None, 0.0, None)), 2);
    assert_eq!(b.add(fault(Target::Link, None, 0.0, None)), 3);
    assert_eq!(b.faults().len(), 4);
    assert_eq!(b.faults()[3].target, Target::Link);
}

#[test]
fn a_clear_ends_removes_or_narrows_each_fault_it_names() {
    let faults = vec![
        fault(Target::Actuator, None, 0.0, None),         // 1: all joints
        fault(Target::Actuator, Some(2), 0.0, Some(5.0)), // 2: joint 2
        fault(Target::Sensor, Some(1), 0.0, None),        // 3: sensor, joint 1
        fault(Target::Link, None, 0.0, None),             // 4: the link
        fault(Target::Actuator, None, 3.0, None),         // 5: all joints, later
        fault(Target::Actuator, Some(1), 0.0, Some(0.5)), // 6: already over
        fault(Target::Sensor, Some(2), 4.0, None),        // 7: sensor, joint 2, from 4 s
    ];
    let mut b = boundary(faults, 3);
    let s = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    assert_eq!(
        b.clear(Some(Target::Actuator), Some(2), 1.0),
        s(&["fault 1 no longer acts on joint 2", "fault 2 ended", "fault 5 no longer acts on joint 2"])
    );
    assert_eq!(b.faults()[1].end, Some(1.0));
    assert_eq!(b.faults()[0].end, None);
    assert_eq!(b.cleared_joints(0), vec![(2, 1.0)]);
    assert_eq!(b.clear(Some(Target::Actuator), Some(2), 1.0), s(&[]), "done already: nothing left on joint 2");
    assert_eq!(
        b.clear(None, Some(1), 2.0),
        s(&["fault 1 no longer acts on joint 1", "fault 3 ended", "fault 5 no longer acts on joint 1"]),
        "a link fault acts on no joint"
    );
    assert_eq!(b.faults()[2].end, Some(2.0));
    assert!(b.active(0, 2.0) && b.active(3, 2.0));
    // The last joint: the all-joints faults end, or never start.
    assert_eq!(b.clear(None, Some(3), 2.5), s(&["fault 1 ended", "fault 5 removed before it started"]));
    assert_eq!(b.faults()[0].end, Some(2.5));
    assert_eq!(b.cleared_joints(0), vec![(1, 2.0), (2, 1.0)], "joint 3 was cleared with the fault's end");
    assert!(b.removed(4) && !b.removed(0) && !b.removed(6));
    assert_eq!(b.faults()[4].end, None);
    assert!(!b.active(0, 2.5) && b.active(0, 2.4999));
    assert!(!b.active(4, 3.5), "a removed fault never acts");
    assert_eq!(b.clear(Some(Target::Link), None, 3.0), s(&["fault 4 ended"]));
    assert_eq!(b.faults()[3].end, Some(3.0));
    assert_eq!(b.clear(Some(Target::Sensor), None, 4.0), s(&["fault 7 removed before it started"]), "starting at 4 s: never");
    assert_eq!(b.clear(None, None, 6.0), s(&[]), "everything is over");
}

#[test]
fn the_longest_delay_adds_every_part_once() {
    let mut lat = fault(Target::Link, None, 0.0, None);
    lat.latency = Some(Secs(1e-3));
    lat.jitter = Some(Secs(5e-4));
    let mut later = fault(Target::Link, None, 9.0, None);
    later.latency = Some(Secs(7e-3));
    let mut not_link = fault(Target::Actuator, None, 0.0, None);
    not_link.latency = Some(Secs(100.0));
    let links = Links {
        sensor: Link::new(100_000, 50_000, 1, 1),
        observer: Link::new(200_000, 0, 1, 2),
        controller: Link::new(400_000, 10_000, 1, 3),
    };
    let mut b = Boundary::new(vec![lat, later, not_link], 2 * MS, Sampler::new(MS, 300_000, 1), 1, 2, 7).with_links(links);
    // 0.3 + 2 + (0.15 + 0.2 + 0.41) + (1.5 + 7) ms.
    assert_eq!(b.max_delay(), 11_560_000);
    b.clear(Some(Target::Link), None, 5.0);
    assert!(b.removed(1));
    assert_eq!(b.max_delay(), 4_560_000, "a removed link fault adds nothing");
}

#[test]
fn a_fault_acts_on_the_joints_it_names_between_start_and_end() {
    let faults = vec![
        fault(Target::Actuator, None, 1.0, Some(2.0)),
        fault(Target::Sensor, Some(2), 0.5, None),
        fault(Target::Link, None, 0.0, Some(0.25)),
        // Joint 3 of a two-joint robot: on no joint.
        fault(Target::Actuator, Some(3), 0.0, None),
    ];
    let b = boundary(faults, 2);
    for (t, want) in [(0.0, 0b0100), (0.25, 0), (0.5, 0b0010), (1.0, 0b0011), (1.999, 0b0011), (2.0, 0b0010)] {
        assert_eq!(b.flags(t), want, "t = {t}");
        for i in 0..4 {
            assert_eq!(b.active(i, t), want & (1 << i) != 0, "fault {} at {t}", i + 1);
        }
    }
    // Bits for faults 1-64 only.
    let b = boundary(vec![fault(Target::Actuator, None, 0.0, None); 66], 1);
    assert_eq!(b.flags(1.0), u64::MAX);
}

#[test]
fn the_drive_composes_the_actuator_faults_acting_on_each_joint() {
    let mut loss = fault(Target::Actuator, Some(1), 1.0, Some(2.0));
    loss.loss = Some(0.25);
    let mut bias = fault(Target::Actuator, None, 0.0, None);
    bias.bias = Some(1.0);
    let mut sensor = fault(Target::Sensor, None, 0.0, None);
    sensor.bias = Some(100.0);
    let mut later = fault(Target::Actuator, Some(2), 3.0, None);
    later.stuck = Some(-9.0);
    let mut b = boundary(vec![loss, bias, sensor, later], 2);
    b.clear(None, Some(2), 2.5);
    let drive = |b: &Boundary, t: f64| {
        let mut tau = [8.0; MAX_DOF];
        b.drive(bus::from_secs(t), &mut tau);
        assert_eq!(tau[2..], [8.0; MAX_DOF - 2], "beyond the robot's joints");
        [tau[0], tau[1]]
    };
    // τa = τ(1 − loss) + bias; the bias ends on joint 2 at its clear, the
    // stuck fault was removed by it.
    assert_eq!(drive(&b, 0.5), [9.0, 9.0]);
    assert_eq!(drive(&b, 1.0), [7.0, 9.0]);
    assert_eq!(drive(&b, 2.0), [9.0, 9.0]);
    assert_eq!(drive(&b, 2.499_999_999), [9.0, 9.0]);
    assert_eq!(drive(&b, 2.5), [9.0, 8.0]);
    assert_eq!(drive(&b, 3.5), [9.0, 8.0]);
}

#[test]
fn sensor_faults_bias_quantise_and_hold_the_measured_positions() {
    let mut bias = fault(Target::Sensor, Some(1), 0.0, None);
    bias.bias = Some(0.1);
    bias.ramp = Some(2.0);
    let mut quant = fault(Target::Sensor, Some(2), 0.0, Some(1.0));
    quant.quantization = Some(0.05);
    let mut actuator = fault(Target::Actuator, None, 0.0, None);
    actuator.bias = Some(50.0);
    let mut later = fault(Target::Sensor, Some(3), 5.0, None);
    later.bias = Some(50.0);
    let mut b = boundary(vec![bias, quant, actuator, later], 3);
    b.clear(None, Some(3), 0.0);
    let m = b.sensor(&sensors(500, &[0.3, 0.123, 0.2]));
    assert_eq!((m.h.run, m.h.step, m.h.t, m.dof, m.held), (7, 500, 500 * MS, 3, 0));
    // β(0.5 s) = 1 − e^{−2 · 0.5}; 0.123 to the nearest 0.05.
    assert!((m.q[0] - (0.3 + 0.1 * (1.0 - (-1.0f64).exp()))).abs() < 1e-15, "{}", m.q[0]);
    assert!((m.q[1] - 0.1).abs() < 1e-15, "{}", m.q[1]);
    assert_eq!((m.q[2], m.qd[..3].to_vec()), (0.2, vec![10.0, 11.0, 12.0]));
    assert_eq!(m.tau, [0.0; MAX_DOF], "no torque applied yet");
    // The quantisation ends at 1 s; the removed fault never acts.
    let m = b.sensor(&sensors(1000, &[0.3, 0.123, 0.2]));
    assert_eq!((m.q[1], m.q[2]), (0.123, 0.2));
    let m = b.sensor(&sensors(6000, &[0.3, 0.123, 0.2]));
    assert_eq!(m.q[2], 0.2);
    // The last applied torque rides along.
    let c = command(6000, &[1.0, -2.0, 3.0]);
    let (at, dropped) = b.link(&c);
    b.actuator(&c, &c.tau, at, dropped);
    assert_eq!(b.sensor(&sensors(6001, &[0.0; 3])).tau[..3], [1.0, -2.0, 3.0]);
}

#[test]
fn sensor_noise_is_gaussian_and_a_dropout_holds_the_last_sample() {
    let mut noise = fault(Target::Sensor, Some(1), 0.0, None);
    noise.bias = Some(0.5);
    noise.noise_std = Some(0.01);
    let mut drop = fault(Target::Sensor, Some(2), 0.0, None);
    drop.dropout = Some(0.3);
    let mut b = boundary(vec![noise, drop], 2);
    let n = 20_000;
    let (mut q0, mut held, mut prev) = (Vec::new(), 0, None::<bus::Measurement>);
    for k in 0..n {
        let m = b.sensor(&sensors(k, &[1.0, k as f64]));
        q0.push(m.q[0] - 1.0);
        assert_eq!(m.held & 1, 0, "joint 1 is never held");
        if m.held & 2 != 0 {
            let p = prev.expect("a held sample repeats the one before");
            assert_eq!((m.q[1], m.qd[1]), (p.q[1], p.qd[1]));
            held += 1;
        } else {
            assert_eq!(m.q[1], k as f64);
        }
        prev = Some(m);
    }
    let (mean, sd) = stats(&q0);
    assert!((mean - 0.5).abs() < 5.0 * 0.01 / (n as f64).sqrt(), "mean {mean}");
    assert!((sd - 0.01).abs() < 0.03 * 0.01, "sd {sd}");
    // Binomial(n, 0.3): within 5 standard deviations.
    let p = held as f64 / n as f64;
    assert!((p - 0.3).abs() < 5.0 * (0.3 * 0.7 / n as f64).sqrt(), "held {p}");
}

#[test]
fn the_link_delays_and_drops_commands_while_its_faults_act() {
    let mut lat = fault(Target::Link, None, 1.0, Some(2.0));
    lat.latency = Some(Secs(3e-3));
    let mut jit = fault(Target::Link, None, 3.0, Some(4.0));
    jit.jitter = Some(Secs(5e-4));
    let mut drop = fault(Target::Link, None, 5.0, Some(6.0));
    drop.drop = Some(0.25);
    let mut removed = fault(Target::Link, None, 9.0, None);
    removed.latency = Some(Secs(1.0));
    removed.drop = Some(1.0);
    let mut actuator = fault(Target::Actuator, None, 0.0, None);
    actuator.latency = Some(Secs(1.0));
    let links = Links { sensor: Link::new(100_000, 0, 1, 1), observer: Link::new(200_000, 0, 1, 2), controller: Link::new(0, 0, 1, 3) };
    let mut b = Boundary::new(vec![lat, jit, drop, removed, actuator], 2 * MS, Sampler::new(MS, 0, 1), 5, 1, 7).with_links(links);
    b.clear(Some(Target::Link), None, 8.0);
    let base = 2 * MS + 300_000;
    let mut offsets = Vec::new();
    let mut drops = 0;
    for k in 0..10_000u64 {
        let c = command(k, &[1.0]);
        let (at, dropped) = b.link(&c);
        let t = k as Time * MS;
        let extra = at - t - base;
        match k {
            1000..2000 => assert_eq!((extra, dropped), (3 * MS, 0), "step {k}"),
            3000..4000 => offsets.push(extra as f64),
            5000..6000 => drops += dropped,
            // After the 3 ms fault ends, in order: no command overtakes.
            2000..2003 => assert_eq!((at, dropped), (1999 * MS + base + 3 * MS, 0), "step {k}"),
            _ => assert_eq!((extra, dropped), (0, 0), "step {k}"),
        }
        b.actuator(&c, &c.tau, at, dropped);
    }
    assert_uniform("link fault jitter", &offsets, 5e5);
    let p = drops as f64 / 1000.0;
    assert!((p - 0.25).abs() < 5.0 * (0.25 * 0.75 / 1000f64).sqrt(), "dropped {p}");
}

#[test]
fn an_actuation_carries_the_command_or_after_a_drop_the_last_torque() {
    let mut b = Boundary::new(vec![], 0, Sampler::new(MS, 0, 1), 1, 2, 7);
    let c = command(5, &[1.0, 2.0]);
    let a = b.actuator(&c, &c.tau, 5 * MS + 300, 0);
    assert_eq!((a.h.run, a.h.step, a.h.t, a.dof, a.dropped), (7, 5, 5 * MS, 2, 0));
    assert_eq!((a.tau[..2].to_vec(), a.apply_at, a.next_sample), (vec![1.0, 2.0], 5 * MS + 300, 6 * MS));
    let c = command(6, &[-4.0, 4.0]);
    let a = b.actuator(&c, &c.tau, 6 * MS, 1);
    assert_eq!((a.dropped, a.tau[..2].to_vec(), a.next_sample), (1, vec![1.0, 2.0], 7 * MS), "the plant keeps the last torque");
    // A later command never applies before the last applied one.
    let (at, _) = b.link(&command(0, &[0.0, 0.0]));
    assert_eq!(at, 5 * MS + 300);
    let c = command(7, &[3.0, 3.0]);
    let a = b.actuator(&c, &c.tau, 7 * MS, 0);
    assert_eq!((a.dropped, a.tau[..2].to_vec()), (0, vec![3.0, 3.0]));
    assert_eq!(b.link(&command(1, &[0.0, 0.0])).0, 7 * MS);
}

#[test]
fn edges_are_the_next_actuator_switches_in_order_without_repeats() {
    let s = bus::from_secs;
    let faults = vec![
        fault(Target::Actuator, Some(1), 0.3, Some(0.6)),
        fault(Target::Actuator, None, 0.1, Some(0.3)),
        fault(Target::Sensor, None, 0.15, Some(0.35)),
        fault(Target::Actuator, Some(2), 0.2, Some(f64::INFINITY)),
        fault(Target::Actuator, None, 0.05, None),
        fault(Target::Actuator, Some(1), 2.0, None),
        fault(Target::Actuator, None, 0.07, Some(0.08)),
    ];
    let mut b = boundary(faults, 2);
    // Ends fault 1 at 0.4 s, fault 5 on joint 1 only, removes fault 6.
    b.clear(Some(Target::Actuator), Some(1), 0.4);
    assert!(b.removed(5) && b.faults()[0].end == Some(0.4) && b.cleared_joints(4) == vec![(1, 0.4)]);
    // Switches: 0.05, 0.07, 0.08, 0.1, 0.2, 0.3 and 0.4 s; not the sensor
    // fault's, not an infinite end, not the removed fault's start.
    let mut out = [0; bus::SWITCHES];
    assert_eq!(b.edges(0, &mut out), 4);
    assert_eq!(out, [s(0.05), s(0.07), s(0.08), s(0.1)], "the first four");
    assert_eq!(b.edges(s(0.08), &mut out), 4, "strictly after");
    assert_eq!(out, [s(0.1), s(0.2), s(0.3), s(0.4)]);
    let mut out = [0; bus::SWITCHES];
    assert_eq!(b.edges(s(0.2), &mut out), 2);
    assert_eq!(out[..2], [s(0.3), s(0.4)]);
    assert_eq!(b.edges(s(0.4), &mut out), 0);
}

#[test]
fn a_drive_encoder_measures_whole_counts_and_a_count_loss_shifts_them() {
    // 1000 counts a motor turn through a gear of 50: 2π/50000 rad a count.
    let r = std::f64::consts::TAU / 50_000.0;
    let mut loss = fault(Target::Drive, Some(2), 0.005, Some(0.008));
    loss.encoder_loss = Some(3.0);
    let mut enc = [0.0; MAX_DOF];
    enc[..2].copy_from_slice(&[r, r]);
    let mut b = boundary(vec![loss], 3).with_encoder(enc);
    let q = [0.123456789, -0.5 * r + 1e-12, 0.7];
    for step in 0..10 {
        let m = b.sensor(&sensors(step, &q));
        let lost = if (5..8).contains(&step) { 3.0 } else { 0.0 };
        assert_eq!(m.q[0], (q[0] / r).round() * r, "step {step}");
        assert_eq!(m.q[1], ((q[1] / r).round() - lost) * r, "step {step}");
        // Joint 3 has no encoder: its position passes as it is.
        assert_eq!(m.q[2], q[2]);
        assert!((m.q[0] - q[0]).abs() <= r / 2.0);
    }
}
