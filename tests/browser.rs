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
function __done(res){const p=document.createElement('pre');p.id='cosim-check';p.textContent=JSON.stringify(res);document.body.appendChild(p);}
function __step(res,f){try{f();}catch(e){res.errors.push('checker: '+e);__done(res);return false;}return true;}
addEventListener('load',()=>setTimeout(()=>{
 const res={errors:__errs,figs:0,empty:[],zoomed:null,panned:null};let c,o,before,mid;
 if(!__step(res,()=>{
  const figs=[...document.querySelectorAll('.fig')];res.figs=figs.length;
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
    // one the supervisor stops as diverged, one that runs to 1e29 rad with status ok.
    let cases: [(&str, &[&str], bool); 4] = [
        ("fault", &["--set", "run.duration=6", "--set", "fault=[{target=\"actuator\", joint=1, loss=0.9, start=3}]"], true),
        ("plain", &["--set", "run.duration=6"], true),
        ("diverged", &["--set", "disturbance.step=[{value=[1e308, 1e308], at=0.5}]", "--set", "run.duration=2"], false),
        ("blowup", &["--set", "controller.kp=[3e6,3e6]", "--set", "timing.integrator=\"euler\"", "--set", "run.duration=1"], true),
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
                .args(["node", r, "--connect", &ep, "--host", "B", "--connect-timeout", "60"])
                .env("COSIM_IOX2_ROOT", dir.join("iox2-b"))
                .stderr(std::process::Stdio::null())
                .spawn()
                .unwrap()
        })
        .collect();
    let split = ["--set", "run.duration=3", "--place", "observer=remote", "--place", "controller=remote", "--listen", &ep];
    let o = run(&planar, &runs.join("split"), &split);
    assert!(o.status.success(), "split: {}", String::from_utf8_lossy(&o.stderr));
    assert!(b.iter_mut().all(|c| c.wait().unwrap().success()), "host B's nodes failed");
    let split_report = report(&[&runs.join("split")], None);
    assert!(std::fs::read_to_string(&split_report).unwrap().contains("Network time per step"));
    pages.push(split_report);
    pages.push(report(&[&runs.join("fault"), &runs.join("plain"), &runs.join("blowup")], Some(&dir.join("comparison.html"))));

    let mut failures = Vec::new();
    for p in &pages {
        let v = check(p, &dir);
        let errors = v["errors"].as_array().unwrap();
        let empty = v["empty"].as_array().unwrap();
        let figs = v["figs"].as_u64().unwrap();
        if !errors.is_empty() || !empty.is_empty() || figs < 3 || v["zoomed"] != true || v["panned"] != true {
            failures.push(format!("{}: {v}", p.display()));
        }
    }
    assert!(failures.is_empty(), "{} of {} pages failed:\n{}", failures.len(), pages.len(), failures.join("\n"));
}
