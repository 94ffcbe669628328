"""Push a held object and write the push's eps_contact curve: python3 push.py [URL] [OUT.csv]"""
import os, sys
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from graspd_client import Server, push

url = sys.argv[1] if len(sys.argv) > 1 else "http://127.0.0.1:8080"
out = sys.argv[2] if len(sys.argv) > 2 else "push_eps_contact.csv"
with Server(url, token=os.environ.get("GRASPD_TOKEN")).create_session("hold", physics="ode") as s:
    s.subscribe(["telemetry", "events"], rate_hz=100)
    s.wait_for_event("touch", timeout_s=30)          # the hand has closed on the object
    push(s, impulse_N_s=0.05, direction=(0, 1, 0))   # the point: the object's side facing the push
    rows = s.record_csv(out, seconds=2.0, columns=["t_s", "eps_contact", "eps_grasp"])
print(f"{out}: {rows} rows of eps_contact over 2 s after a 0.05 N s push")
