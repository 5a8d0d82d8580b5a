// The page's entry: starts the views and switches between them by the
// URL's hash (#live, #params, #gains, #logs), so each view has an address;
// shows the link's state in the header.
//
// In: the hash, the MAVLink link's state. Out: which view is shown.

import { mav } from "./mav.js";
import * as live from "./live.js";
import * as params from "./params.js";
import * as gains from "./gains.js";
import * as logs from "./logs.js";

const VIEWS = { live, params, gains, logs };
let current = null;

function route() {
  const name = location.hash.replace("#", "") || "live";
  const next = VIEWS[name] ? name : "live";
  if (next === current) return;
  if (current) VIEWS[current].hide();
  for (const key of Object.keys(VIEWS)) {
    document.getElementById(`view-${key}`).hidden = key !== next;
  }
  for (const a of document.querySelectorAll("#tabs a")) {
    a.classList.toggle("active", a.dataset.view === next);
  }
  current = next;
  window.scrollTo(0, 0);
  document.body.dataset.view = next;
  VIEWS[next].show();
}

function linkState(open, sysid) {
  const el = document.getElementById("conn");
  if (!open) {
    el.textContent = "daemon not connected";
    el.className = "pill off";
  } else if (sysid === null) {
    el.textContent = "waiting for the vehicle";
    el.className = "pill off";
  } else {
    el.textContent = `vehicle ${sysid}`;
    el.className = "pill on";
  }
  el.dataset.state = !open ? "closed" : sysid === null ? "open" : "vehicle";
}

for (const v of Object.values(VIEWS)) v.init();
mav.onState(linkState);
window.addEventListener("hashchange", route);
route();
