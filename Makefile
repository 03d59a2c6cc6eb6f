# make run   - set up .venv and run the main job
# make test  - set up .venv and run the tests
# make bench - the peer benchmark against python-agentspeak (own environment)
# make safety - the NAO hand-push safety benchmark
# make faults - sensor faults injected into the simulated NAO, and how the mind classified them
# make fuzz  - the fuzzing harness, 1,000,000 mutated plans, manifests and CSVs
# make empathy - the empathy benchmark (Observer and Mediator, 50 runs per row)
# make bench-check - asaf-bdi check on 1 MB plan files, clean and with 100 errors
# make bench-startup - asaf-bdi check and --help started 20 times each, against their targets
# make bench-naoqi - the NAOqi link on loopback, and end-to-end runs over it
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: run test bench bench-check bench-startup bench-naoqi safety faults fuzz empathy check fmt clean

# the compiled modules (asaf_bdi/compiled.py, MODULES) are built again when their sources
# or their .pxd types change
COMPILED := $(shell $(PYTHON) -c "import ast; t = ast.parse(open('asaf_bdi/compiled.py').read()); \
  print(*[m.replace('.', '/') + '.py' for n in t.body if isinstance(n, ast.Assign) \
  and getattr(n.targets[0], 'id', '') == 'MODULES' for m in ast.literal_eval(n.value)])")
$(STAMP): pyproject.toml setup.py asaf_bdi/compiled.py $(COMPILED) \
          $(wildcard asaf_bdi/*.pxd asaf_bdi/*/*.pxd)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e '.[test]'
	touch $(STAMP)
	@echo "asaf-bdi is installed in $(VENV): run it as $(BIN)/asaf-bdi, or put it on your PATH with: source $(VENV)/bin/activate"

run: $(STAMP)
	$(BIN)/asaf-bdi run

safety: $(STAMP)
	$(BIN)/asaf-bdi bench safety --episodes 200 --out out/safety

faults: $(STAMP)
	$(BIN)/asaf-bdi bench faults --out out/faults

fuzz: $(STAMP)
	$(BIN)/python bench/fuzz.py --inputs 1000000 --seed 0

empathy: $(STAMP)
	$(BIN)/asaf-bdi bench empathy --out out/bench-empathy
	$(BIN)/python bench/empathy_speeds.py

test: $(STAMP)
	$(BIN)/lint-imports
	$(BIN)/python -m pytest

check: $(STAMP)
	$(BIN)/asaf-bdi check plans/examples/*.plan
	$(BIN)/asaf-bdi check --manifest bench/robot.yaml bench/peer.plan

fmt: $(STAMP)
	$(BIN)/asaf-bdi fmt plans/examples/*.plan bench/*.plan

bench: $(STAMP)
	$(BIN)/python bench/peer.py

clean:
	rm -rf $(VENV) bench/.venv-peer build *.egg-info .pytest_cache .hypothesis out reports

bench-check: $(STAMP)
	$(BIN)/python bench/check_speed.py

bench-startup: $(STAMP)
	$(BIN)/python bench/startup.py

bench-naoqi: $(STAMP)
	$(BIN)/asaf-bdi bench naoqi --out out/bench-naoqi
	$(BIN)/python bench/naoqi_runs.py --seeds 10
