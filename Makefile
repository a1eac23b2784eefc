# Shocks in jammed ductile granular media with YADE: set-up, plugin, campaigns, tests.
# `make help` lists the targets and variables (setup/targets.md, the README's table).

SHELL        := /bin/bash
PYTHON       := /usr/bin/python3
YADE_VERSION := 2025.2.0
YADE_CACHE   ?= $(HOME)/.cache/brake-shock
YADE_ROOT    := $(YADE_CACHE)/yade-$(YADE_VERSION)
YADE_INSTALL := $(YADE_ROOT)/install
YADE_STAMP   := $(YADE_INSTALL)/.setup-complete
YADE_LIBDIR  := lib/x86_64-linux-gnu/yade-$(YADE_VERSION)
TOP          := $(abspath .)
BUILD        := $(TOP)/build
# This clone's view of the cached YADE: the same files (symlinked) plus our plugin in its own
# subfolder of the library directory, where YADE loads every lib*.so at start.
PREFIX       := $(BUILD)/yade-prefix
# two libraries, each one translation unit of its folder's sources: the contact law (Brake's law and
# its frictionless geometry) and the impact's engines (probe, integrator, prefetch, array step)
LAW_LIB      := $(PREFIX)/$(YADE_LIBDIR)/brake/libBrakeLaw.so
ENGINES_LIB  := $(PREFIX)/$(YADE_LIBDIR)/brake/libImpactEngines.so
LAW_SOURCES  := contact_law/Brake.cpp contact_law/NormalScGeom.cpp
ENGINE_SOURCES := yade_scripts/ImpactProbe.cpp yade_scripts/SphereNewtonIntegrator.cpp \
                  yade_scripts/InteractionPrefetch.cpp yade_scripts/ArrayStep.cpp
DEFAULTS_HPP := $(BUILD)/include/BrakeDefaults.hpp
# LAMMPS, built with Brake's law (contact_law/lammps/) into the same cache, linked into build/lammps/
LAMMPS_ROOT  := $(YADE_CACHE)/lammps-20250204
LAMMPS_STAMP := $(LAMMPS_ROOT)/install/.setup-complete
# the law's arithmetic, one header for both engines (the plugin and the LAMMPS sub-model)
LAW_HEADER   := contact_law/brake_law.hpp
LAMMPS_LAW   := $(wildcard contact_law/lammps/*.h contact_law/lammps/*.cpp) $(LAW_HEADER)
LMP          := $(BUILD)/lammps/lmp
PYTEST_ARGS  ?=
CAMPAIGN     ?= default
JOBS         ?= $(shell nproc)
YADE         := $(TOP)/bin/yade
# where campaigns keep states/, runs/, results/ (and their make rules in build/campaigns/)
WORK         ?= $(TOP)
export SHOCK_WORKDIR := $(abspath $(WORK))

.PHONY: help setup deps yade lammps plugin test clean campaign campaign-runs progress batch-table slurm crosscheck large benchmark accuracy movie movies
.DELETE_ON_ERROR:

# YADE, then its two libraries side by side (about 65 s each), in a make of their own
setup: deps
	@$(MAKE) --no-print-directory --silent -j$(JOBS) DEPS_CHECKED=1 yade plugin bin/yade bin/yade-batch
	@$(MAKE) --no-print-directory --silent DEPS_CHECKED=1 lammps

deps:
	@$(if $(DEPS_CHECKED),true,setup/install_deps.sh)

yade: $(YADE_STAMP)

# the script itself decides whether the cached build matches its configuration (exits at once if so)
$(YADE_STAMP): setup/build_yade.sh setup/yade_sources.py | deps
	@setup/build_yade.sh "$(YADE_CACHE)"

lammps: $(LMP)

# the script decides whether the cached build matches its configuration and the law's sources
$(LAMMPS_STAMP): setup/build_lammps.sh setup/lammps_styles.py $(LAMMPS_LAW) | deps
	@setup/build_lammps.sh "$(YADE_CACHE)" "$(TOP)/contact_law/lammps" "$(TOP)/$(LAW_HEADER)"

$(LMP): $(LAMMPS_STAMP)
	@mkdir -p $(dir $@) && ln -sfn $(LAMMPS_ROOT)/install/bin/lmp $@

# the overlay prefix is remade when the cached install changes
$(PREFIX)/.mirrored: $(YADE_STAMP)
	@rm -rf $(PREFIX) && mkdir -p $(PREFIX)
	@cp -rs $(YADE_INSTALL)/. $(PREFIX)/
	@touch $@

$(DEFAULTS_HPP): contact_law/materials/brass260.json contact_law/__main__.py contact_law/brake.py
	@mkdir -p $(dir $@)
	@$(PYTHON) -m contact_law cxx-defaults > $@

$(LAW_LIB): $(LAW_SOURCES) $(LAW_SOURCES:.cpp=.hpp) $(LAW_HEADER) $(DEFAULTS_HPP) $(PREFIX)/.mirrored setup/build_plugin.sh
	@setup/build_plugin.sh $(YADE_ROOT)/build $@ $(LAW_SOURCES) $(TOP)/contact_law $(BUILD)/include

# the array step carries the law's arithmetic (brake_law.hpp) for its own contacts
$(ENGINES_LIB): $(ENGINE_SOURCES) $(ENGINE_SOURCES:.cpp=.hpp) yade_scripts/PairKey.hpp $(LAW_HEADER) $(PREFIX)/.mirrored setup/build_plugin.sh
	@setup/build_plugin.sh $(YADE_ROOT)/build $@ $(ENGINE_SOURCES) $(TOP)/yade_scripts $(TOP)/contact_law

# YADE loads every lib*.so of the folder: a library of an earlier layout would define classes twice
plugin: $(LAW_LIB) $(ENGINES_LIB)
	@find $(dir $(LAW_LIB)) -maxdepth 1 -name 'lib*.so' $(foreach lib,$^,! -name $(notdir $(lib))) -print -delete

# yade-batch runs its jobs through bin/yade (so they start without servers too; --executable overrides)
bin/yade bin/yade-batch: setup/launcher.sh.in Makefile
	@mkdir -p bin
	@sed -e 's|@PREFIX@|$(PREFIX)|' -e 's|@TOP@|$(TOP)|' \
	     -e 's|@PROGRAM@|$(YADE_INSTALL)/bin/yade-$(YADE_VERSION)$(if $(findstring batch,$@),-batch)|' \
	     -e 's|@OPTIONS@|$(if $(findstring batch,$@),--executable $(TOP)/bin/yade )|' \
	     -e 's|@VERSION@|$(YADE_VERSION)|' $< > $@.tmp && chmod +x $@.tmp && mv $@.tmp $@

# A campaign: expand the grid into make rules, run what is unfinished (in parallel, resumable:
# finished runs are kept, interrupted ones rerun), then the analysis, figures and report.
campaign: setup
	@$(PYTHON) -m campaigns.grid make $(CAMPAIGN) > /dev/null
	@$(MAKE) --no-print-directory -j$(JOBS) -f Makefile -f $(SHOCK_WORKDIR)/build/campaigns/$(CAMPAIGN).mk campaign-runs
	@$(PYTHON) -m campaigns.grid progress $(CAMPAIGN) --line --jobs $(JOBS)
	@$(PYTHON) -m postprocess all $(CAMPAIGN) --jobs $(JOBS)

.SECONDEXPANSION:
campaign-runs: $$(CAMPAIGN_RUNS)

progress:
	@$(PYTHON) -m campaigns.grid progress $(CAMPAIGN) --line --jobs $(JOBS)

# YADE's impacts against LAMMPS, both laws, and the plugin's elastic law against YADE's own Hertz law
crosscheck: setup
	@$(PYTHON) -m crosscheck

# the 1.6 m x 16 m channel (22,000 granules) in YADE and in LAMMPS over 1 and 2 MPI ranks
large: setup
	@$(PYTHON) -m benchmarks.large_channel

# throughput of YADE (Brake, elastic switch, YADE's Hertz-Mindlin; 1 and 2 threads) against LAMMPS,
# and how the cost grows with the channel (benchmarks/scaling.py)
benchmark: setup
	@$(PYTHON) -m benchmarks.throughput
	@$(PYTHON) -m benchmarks.scaling
	@$(PYTHON) -m benchmarks.jamming

# speed against accuracy: the runs of campaigns/accuracy.toml, then benchmarks/accuracy.py; then
# the default campaign at its steps and at the study's, side by side (benchmarks/campaign_cost.py)
accuracy: setup
	@$(PYTHON) -m campaigns.grid make accuracy > /dev/null
	@$(MAKE) --no-print-directory -j$(JOBS) -f Makefile -f $(SHOCK_WORKDIR)/build/campaigns/accuracy.mk campaign-runs CAMPAIGN=accuracy
	@$(PYTHON) -m benchmarks.accuracy
	@$(PYTHON) -m benchmarks.campaign_cost --campaign default --jobs $(JOBS)

batch-table:
	@mkdir -p $(SHOCK_WORKDIR)/results/$(CAMPAIGN)
	@$(PYTHON) -m campaigns.grid table $(CAMPAIGN) > $(SHOCK_WORKDIR)/results/$(CAMPAIGN)/batch-table.txt
	@echo "wrote $(SHOCK_WORKDIR)/results/$(CAMPAIGN)/batch-table.txt"

# SLURM job scripts and their submit script in $(WORK)/build/slurm/$(CAMPAIGN)/ (campaigns/slurm.py);
# SLURM_PARTITION, SLURM_ACCOUNT, SLURM_TIME, SLURM_MEM set their #SBATCH lines (defaults there)
slurm:
	@$(PYTHON) -m campaigns.slurm write $(CAMPAIGN) $(if $(SLURM_PARTITION),--partition '$(SLURM_PARTITION)') \
	    $(if $(SLURM_ACCOUNT),--account '$(SLURM_ACCOUNT)') $(if $(SLURM_TIME),--time '$(SLURM_TIME)') \
	    $(if $(SLURM_MEM),--mem '$(SLURM_MEM)')

# a movie of one run: make movie RUN=KEY (KEY a directory under $(WORK)/runs) writes its movie.mp4
# there (postprocess/view/movie.py; a GIF without ffmpeg)
movie: deps
	@test -n '$(RUN)' || { echo "usage: make movie RUN=KEY, KEY a run directory under $(SHOCK_WORKDIR)/runs"; exit 2; }
	@$(PYTHON) -m postprocess movie '$(SHOCK_WORKDIR)/runs/$(RUN)'

# the report's movies (Brake, P0 = 212 kPa, u_p = 0.8 and 70 m/s) into results/CAMPAIGN/movies/, linked
# from its report.md (40 s for both on 2 cores, more than make campaign should add: not part of it)
movies: deps
	@$(PYTHON) -m postprocess movies $(CAMPAIGN)

help:
	@cat setup/targets.md

test: setup
	$(PYTHON) -m pytest -n $(JOBS) --dist loadgroup tests $(PYTEST_ARGS)

clean:
	rm -rf $(BUILD) bin

# a finished state or run is never deleted by make, whatever happens downstream
.SECONDARY:
