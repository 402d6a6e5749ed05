//! Every report in a real headless browser: the reports `cosim reproduce
//! all --quick` writes, a comparison of two runs, a fault run and runs that
//! blew up, each opened in Chromium with a checker of this test's own (an
//! error hook before the page's scripts, a pixel count of every figure's
//! canvas after them, a wheel zoom and a Shift-drag pan on a time figure).
//! It fails on any script error, a figure without drawn lines, or a zoom
//! or pan that does not redraw. Chromium: the Debian package `chromium`
//! (.ci/run installs it).

use std::path::{Path, PathBuf};
use std::process::Command;

use cosim_tests::*;

/// Captures errors before any script of the page runs.
const HEAD: &str = r#"<script>window.__errs=[];addEventListener('error',e=>__errs.push('error: '+(e.message||e)));addEventListener('unhandledrejection',e=>__errs.push('rejection: '+e.reason));const __ce=console.error;console.error=(...a)=>{__errs.push('console.error: '+a.join(' '));__ce(...a)};</script>"#;

/// After load: counts saturated opaque pixels (lines; grid, text and the
/// faint fault shading are grey or translucent) on each figure's canvas,
/// then zooms and pans the first joint figure and checks that it redrew.
const TAIL: &str = r#"<script>
function __px(c){const x=c.getContext('2d').getImageData(0,0,c.width,c.height).data;let n=0,h=0;for(let k=0;k<x.length;k+=4){const r=x[k],g=x[k+1],b=x[k+2],a=x[k+3];if(a>200&&Math.max(r,g,b)-Math.min(r,g,b)>40){n++;h=(h*31+k)%1000000007;}}return [n,h];}
function __ev(target,box,type,x,y,o){const r=box.getBoundingClientRect();const init=Object.assign({bubbles:true,cancelable:true,clientX:r.left+x*r.width,clientY:r.top+y*r.height},o);target.dispatchEvent(type==='wheel'?new WheelEvent(type,init):new MouseEvent(type,init));}
function __range(f){const o=f.querySelector('.u-over'),v=f.querySelector('.u-legend .u-series:first-child .u-value');if(!o||!v)return null;const r=[];for(const x of [0.0005,0.9995]){__ev(o,o,'mousemove',x,0.5,{});r.push(parseFloat(v.textContent));}__ev(o,o,'mouseleave',0.5,0.5,{});return r;}
function __yticks(f){const c=f.querySelector('canvas'),o=f.querySelector('.u-over');if(!c||!o)return 0;const cr=c.getBoundingClientRect(),or=o.getBoundingClientRect(),s=c.width/cr.width;const x0=Math.max(0,Math.round((or.left-cr.left-60)*s)),x1=Math.round((or.left-cr.left-12)*s),y0=Math.round((or.top-cr.top)*s),y1=Math.round((or.bottom-cr.top)*s);if(x1<=x0||y1<=y0)return 0;const d=c.getContext('2d').getImageData(x0,y0,x1-x0,y1-y0).data;let n=0;for(let k=0;k<d.length;k+=4)if(d[k+3]>200&&Math.max(d[k],d[k+1],d[k+2])<120)n++;return n;}
function __done(res){const p=document.createElement('pre');p.id='cosim-check';p.textContent=JSON.stringify(res);document.body.appendChild(p);}
function __step(res,f){try{f();}catch(e){res.errors.push('checker: '+e);__done(res);return false;}return true;}
addEventListener('load',()=>setTimeout(()=>{
 const res={errors:__errs,figs:0,empty:[],zoomed:null,panned:null,text:document.body.innerText,shown:[]};let c,o,before,mid;
 if(!__step(res,()=>{
  const figs=[...document.querySelectorAll('.fig')];res.figs=figs.length;
  res.shown=figs.map(f=>({title:f.querySelector('.fig-title').textContent,note:(f.querySelector('.fig-note')||{}).textContent||null,x:__range(f),yticks:__yticks(f)}));
  figs.forEach((f,i)=>{const c=f.querySelector('canvas');if(!c){res.empty.push(i+': no canvas');return;}const [n]=__px(c);if(n<50)res.empty.push(i+' '+f.textContent.slice(0,60)+': '+n+' line pixels');});
  const f=figs.find(f=>f.querySelector('.fig-title').textContent.startsWith('Joint 1'));
  c=f.querySelector('canvas');o=f.querySelector('.u-over');before=__px(c)[1];
  for(let k=0;k<4;k++)__ev(o,o,'wheel',0.3,0.5,{deltaY:-120});
 }))return;
 setTimeout(()=>{if(!__step(res,()=>{mid=__px(c)[1];res.zoomed=mid!==before;
   __ev(o,o,'mousedown',0.5,0.5,{shiftKey:true,button:0});__ev(document,o,'mousemove',0.2,0.5,{shiftKey:true});__ev(document,o,'mouseup',0.2,0.5,{shiftKey:true});
  }))return;
  setTimeout(()=>{if(__step(res,()=>{res.panned=__px(c)[1]!==mid;}))__done(res);},300);},300);
},500));
</script>"#;

/// Debian's Chromium (`scripts/test` installs it where it is missing).
fn chromium() -> PathBuf {
    let p = PathBuf::from("/usr/bin/chromium");
    assert!(p.exists(), "{} is missing: run scripts/test, which installs Debian's chromium", p.display());
    p
}

/// Opens `html` with the checker in headless Chromium; returns its verdict.
fn check(html: &Path, scratch: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(html).unwrap();
    assert!(text.contains("<head>") && text.contains("</body>"), "{}: not a page", html.display());
    let wrapped = text.replacen("<head>", &format!("<head>{HEAD}"), 1).replacen("</body>", &format!("{TAIL}</body>"), 1);
    let page = scratch.join("page.html");
    std::fs::write(&page, wrapped).unwrap();
    let profile = scratch.join("profile");
    let _ = std::fs::remove_dir_all(&profile);
    let o = Command::new(chromium())
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--window-size=1400,1000",
            "--virtual-time-budget=20000",
            "--dump-dom",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("file://{}", page.display()))
        .output()
        .unwrap();
    let dom = String::from_utf8_lossy(&o.stdout);
    let Some(start) = dom.find("<pre id=\"cosim-check\">") else {
        panic!("{}: the checker did not finish\n{}", html.display(), String::from_utf8_lossy(&o.stderr));
    };
    let body = &dom[start + "<pre id=\"cosim-check\">".len()..];
    let json = body[..body.find("</pre>").unwrap()].replace("&quot;", "\"").replace("&lt;", "<").replace("&gt;", ">").replace("&amp;", "&");
    serde_json::from_str(&json).unwrap_or_else(|e| panic!("{}: {e}: {json}", html.display()))
}

/// [`check`] of every page, four Chromiums at a time (each waits on its
/// virtual time more than it computes), in the order of `pages`.
fn check_all(pages: &[PathBuf], scratch: &Path) -> Vec<serde_json::Value> {
    let next = std::sync::atomic::AtomicUsize::new(0);
    let mut out: Vec<Option<serde_json::Value>> = vec![None; pages.len()];
    let done = std::sync::Mutex::new(&mut out);
    std::thread::scope(|s| {
        for w in 0..4 {
            let (next, done, dir) = (&next, &done, scratch.join(format!("chromium-{w}")));
            s.spawn(move || {
                std::fs::create_dir_all(&dir).unwrap();
                loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(page) = pages.get(i) else { break };
                    let v = check(page, &dir);
                    done.lock().unwrap()[i] = Some(v);
                }
            });
        }
    });
    out.into_iter().map(|v| v.expect("every page checked")).collect()
}

fn htmls(d: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(d).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            htmls(&p, out);
        } else if p.extension().is_some_and(|x| x == "html") {
            out.push(p);
        }
    }
}

fn report(dirs: &[&Path], out: Option<&Path>) -> PathBuf {
    let mut c = cosim();
    c.arg("report").args(dirs);
    if let Some(o) = out {
        c.arg("--out").arg(o);
    }
    let o = c.output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    PathBuf::from(String::from_utf8_lossy(&o.stdout).trim())
}

#[test]
fn every_report_renders_in_chromium_without_errors_and_with_drawn_figures() {
    let dir = scratch("browser");
    let repro = dir.join("repro");
    let o = cosim().args(["reproduce", "all", "--quick", "--out"]).arg(&repro).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut pages = Vec::new();
    htmls(&repro, &mut pages);
    // 5 papers, 24 experiments: one report each, and a comparison per paper (three for 003).
    let reports = pages.iter().filter(|p| p.file_name().unwrap() == "report.html").count();
    assert!(reports >= 20 && pages.len() >= reports + 7, "{} pages, {reports} reports", pages.len());

    let runs = dir.join("runs");
    let planar = configs().join("examples/planar2-ctc.toml");
    // A fault run (actuator loss from 3 s on joint 1), a plain one, and two that blow up:
    // one the supervisor stops as diverged, one whose command blows up (status unstable, exit 4).
    let cases: [(&str, &[&str], bool); 4] = [
        ("fault", &["--set", "run.duration=6", "--set", "fault=[{target=\"actuator\", joint=1, loss=0.9, start=3}]"], true),
        ("plain", &["--set", "run.duration=6"], true),
        ("diverged", &["--set", "disturbance.step=[{value=[1e308, 1e308], at=0.5}]", "--set", "run.duration=2"], false),
        ("blowup", &["--set", "controller.kp=[3e6,3e6]", "--set", "timing.integrator=\"euler\"", "--set", "run.duration=1"], false),
    ];
    for (name, args, ok) in cases {
        let o = run(&planar, &runs.join(name), args);
        assert_eq!(o.status.success(), ok, "{name}: {}", String::from_utf8_lossy(&o.stderr));
        pages.push(report(&[&runs.join(name)], None));
    }
    assert_eq!(summary(&runs.join("diverged"))["status"], "diverged");
    // A run split over two "hosts" on loopback (host B's nodes under their
    // own iceoryx2 root): its report adds the network table and figure.
    let ep = format!("tcp/127.0.0.1:{}", 30_000 + std::process::id() % 20_000);
    let mut b: Vec<std::process::Child> = ["observer", "controller"]
        .iter()
        .map(|r| {
            cosim()
                .args(["node", r, "--connect", &ep, "--insecure", "--host", "B", "--connect-timeout", "60"])
                .env("COSIM_IOX2_ROOT", dir.join("iox2-b"))
                .stderr(std::process::Stdio::null())
                .spawn()
                .unwrap()
        })
        .collect();
    let split = ["--set", "run.duration=3", "--place", "observer=remote", "--place", "controller=remote", "--listen", &ep, "--insecure"];
    let o = run(&planar, &runs.join("split"), &split);
    assert!(o.status.success(), "split: {}", String::from_utf8_lossy(&o.stderr));
    assert!(b.iter_mut().all(|c| c.wait().unwrap().success()), "host B's nodes failed");
    let split_report = report(&[&runs.join("split")], None);
    assert!(std::fs::read_to_string(&split_report).unwrap().contains("Network time per step"));
    pages.push(split_report);
    pages.push(report(&[&runs.join("fault"), &runs.join("plain"), &runs.join("blowup")], Some(&dir.join("comparison.html"))));

    let failures: Vec<String> = check_all(&pages, &dir).iter().zip(&pages).flat_map(|(v, p)| page_failures(p, v)).collect();
    assert!(failures.is_empty(), "{} failures in {} pages:\n{}", failures.len(), pages.len(), failures.join("\n"));
}

/// The run directory of a run's own report (`DIR/report.html` beside
/// `DIR/summary.json`), None for a comparison.
fn run_dir_of(page: &Path) -> Option<&Path> {
    page.parent().filter(|d| page.file_name().is_some_and(|n| n == "report.html") && d.join("summary.json").is_file())
}

/// A figure title's own time range: "… transient 0–2 s" is [0, 2].
fn title_range(title: &str) -> Option<[f64; 2]> {
    let (a, b) = title.split_once("transient ")?.1.strip_suffix(" s")?.split_once('–')?;
    Some([a.parse().ok()?, b.parse().ok()?])
}

/// Whether the x range Chromium shows (`shown`, read off the legend at the
/// plot's edges) is `[a, b]`, to 1 % of its span (the samples nearest the edges).
fn spans(shown: &serde_json::Value, [a, b]: [f64; 2]) -> bool {
    let x = |i: usize| shown[i].as_f64().unwrap_or(f64::NAN);
    let tol = 0.01 * (b - a);
    (x(0) - a).abs() <= tol && (x(1) - b).abs() <= tol
}

/// What is wrong with `page` by its checker verdict `v`: script errors, an
/// undrawn figure, a zoom or pan that did not redraw, a figure whose x
/// range is not the one its title names, and, for a run's report, a status,
/// reason or warning of its summary.json that the page does not show.
fn page_failures(page: &Path, v: &serde_json::Value) -> Vec<String> {
    let mut out = Vec::new();
    let mut fail = |what: String| out.push(format!("{}: {what}", page.display()));
    let figs = v["figs"].as_u64().unwrap();
    if !v["errors"].as_array().unwrap().is_empty() || !v["empty"].as_array().unwrap().is_empty() || figs < 3 {
        fail(format!("errors {}, undrawn {}, {figs} figures", v["errors"], v["empty"]));
    }
    if v["zoomed"] != true || v["panned"] != true {
        fail(format!("zoomed {}, panned {}", v["zoomed"], v["panned"]));
    }
    for f in v["shown"].as_array().unwrap() {
        let title = f["title"].as_str().unwrap();
        if let Some(range) = title_range(title).filter(|&r| !spans(&f["x"], r)) {
            fail(format!("{title:?} shows x {} instead of {range:?}", f["x"]));
        }
    }
    if let Some(dir) = run_dir_of(page) {
        let s = summary(dir);
        let text = v["text"].as_str().unwrap();
        let status = format!("status {}", s["status"].as_str().unwrap());
        let reason = s["reason"].as_str().into_iter();
        let warnings = s["warnings"].as_array().unwrap().iter().map(|w| w.as_str().unwrap());
        for missing in std::iter::once(status.as_str()).chain(reason).chain(warnings).filter(|w| !text.contains(w)) {
            fail(format!("does not show {missing:?}"));
        }
    }
    out
}

/// The report.html `cosim run` left in `dir`; a failure when there is none
/// (then `cosim report`'s, so that the page is still checked).
fn report_left_by_run(dir: &Path, failures: &mut Vec<String>) -> PathBuf {
    let page = dir.join("report.html");
    if page.is_file() {
        return page;
    }
    failures.push(format!("cosim run left no report.html in {}", dir.display()));
    report(&[dir], None)
}

/// The largest |tau_cmd| of a trace and its time.
fn torque_peak(dir: &Path) -> (f64, f64) {
    let text = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let taus: Vec<usize> = (0..head.len()).filter(|&i| head[i].starts_with("tau_cmd")).collect();
    let mut peak = (0.0, f64::NAN);
    for l in lines {
        let row: Vec<f64> = l.split(',').map(|v| v.parse().unwrap_or(f64::NAN)).collect();
        for &i in &taus {
            if row[i].abs() > peak.0 {
                peak = (row[i].abs(), row[0]);
            }
        }
    }
    peak
}

/// The number in `text` between `before` and `after`.
fn number_between(text: &str, before: &str, after: &str) -> f64 {
    let rest = &text[text.find(before).unwrap_or_else(|| panic!("no {before:?} in {text:?}")) + before.len()..];
    rest[..rest.find(after).unwrap_or_else(|| panic!("no {after:?} in {rest:?}"))].parse().unwrap_or_else(|e| panic!("{rest:?}: {e}"))
}

#[test]
fn cosim_run_leaves_a_report_whose_figures_and_outcome_match_the_run() {
    let dir = scratch("browser-run");
    // The embedded default (FNN-PPCM on elbow3, 20 s), distributed.
    let default = dir.join("default");
    let o = cosim().args(["run", "--out"]).arg(&default).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut failures = Vec::new();
    let page = report_left_by_run(&default, &mut failures);
    let v = check(&page, &dir);
    failures.extend(page_failures(&page, &v));
    let s = summary(&default);
    let end = s["sim_time_s"].as_f64().unwrap();
    let shown = v["shown"].as_array().unwrap();
    let title = |f: &serde_json::Value| f["title"].as_str().unwrap().to_string();
    // One transient figure per joint, each 0–2 s; every other joint figure the whole run.
    let transients = shown.iter().filter(|f| title(f).ends_with("transient 0–2 s")).count();
    assert_eq!(transients as u64, s["dof"].as_u64().unwrap(), "{:?}", shown.iter().map(title).collect::<Vec<_>>());
    for f in shown.iter().filter(|f| title(f).starts_with("Joint") && title_range(&title(f)).is_none()) {
        if !spans(&f["x"], [0.0, end]) {
            failures.push(format!("{:?} shows x {} instead of [0, {end}]", title(f), f["x"]));
        }
    }
    // The torque figure: y tick labels drawn, and the clip note names the
    // trace's largest |tau_cmd| (its t = 0 spike) and when it happened.
    let torque = shown.iter().find(|f| title(f) == "Commanded torques").expect("a torque figure");
    if torque["yticks"].as_u64().unwrap() < 100 {
        failures.push(format!("the torque figure has no y tick labels ({} dark pixels beside its axis)", torque["yticks"]));
    }
    let (peak, at) = torque_peak(&default);
    match torque["note"].as_str() {
        Some(note) => {
            let (value, t) = (number_between(note, "= ", " N·m at"), number_between(note, "at t = ", " s "));
            if (value.abs() - peak).abs() > 1e-3 * peak || t != at {
                failures.push(format!("the clip note {note:?} does not state the trace's peak |tau_cmd| = {peak} at t = {at}"));
            }
        }
        None => failures.push(format!("the torque figure has no clip note (peak |tau_cmd| = {peak} at t = {at})")),
    }
    // In-process runs: one that ends diverged (its reason shown), one that
    // ends ok with a warning (a finite-difference filter far slower than the reference).
    let cases: [(&str, &str, &[&str]); 2] = [
        (
            "diverged",
            "examples/planar2-ctc.toml",
            &["--set", "disturbance.step=[{value=[1e308, 1e308], at=0.5}]", "--set", "run.duration=2"],
        ),
        (
            "warned",
            "examples/puma560-ctc.toml",
            &["--set", "observer.kind=\"finite_difference\"", "--set", "observer.cutoff_hz=0.05", "--set", "run.duration=3"],
        ),
    ];
    for (name, scenario, args) in cases {
        let out = dir.join(name);
        let o = run(&configs().join(scenario), &out, &[&["--in-process"][..], args].concat());
        assert!(out.join("summary.json").is_file(), "{name}: {}", String::from_utf8_lossy(&o.stderr));
        let page = report_left_by_run(&out, &mut failures);
        failures.extend(page_failures(&page, &check(&page, &dir)));
    }
    assert!(summary(&dir.join("diverged"))["reason"].is_string(), "the diverged run has no reason to show");
    assert!(!summary(&dir.join("warned"))["warnings"].as_array().unwrap().is_empty(), "the warned run has no warning to show");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
