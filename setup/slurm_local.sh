#!/usr/bin/env bash
# A one-node SLURM cluster on this machine, for the live test of `make slurm` (tests/test_slurm.py)
# and by hand:
#   setup/slurm_local.sh start [DIR]   start munged, slurmctld and slurmd, their files in DIR
#                                      (default /tmp/brake-shock-slurm); prints the SLURM_CONF to export
#   setup/slurm_local.sh stop [DIR]    stop the three daemons by the PIDs they wrote in DIR
# Exit status of start: 0 running, 1 failed, 3 SLURM's ports already taken on this machine.
# Needs root (slurmd starts jobs as their users) and Debian's slurm-wlm and munge
# (setup/debian-packages.txt). No systemd is assumed: the daemons are started here. Nothing outside
# DIR is touched: munged gets its own key and socket, slurm.conf points SLURM at them. No accounting
# (sacct does not work): finished jobs stay visible to scontrol for MinJobAge. slurmctld and slurmd
# listen on ports 6817 and 6818 of every address while the cluster runs.
set -euo pipefail

command=${1:-}
dir=$(realpath -m "${2:-/tmp/brake-shock-slurm}")
conf=$dir/slurm.conf
ports=(6817 6818)

die() { echo "slurm_local: $*" >&2; exit 1; }

alive() {  # the PID in file $1 is a running process
    [ -s "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null
}

stop() {
    local pidfile pid pids=()
    # all three at once: each takes 1.5-2 s to shut down
    for pidfile in "$dir/slurmd.pid" "$dir/slurmctld.pid" "$dir/munge/munged.pid"; do
        alive "$pidfile" || continue
        pid=$(cat "$pidfile")
        kill "$pid" && pids+=("$pid")
        echo "slurm_local: stopping $(basename "$pidfile" .pid) (pid $pid)"
    done
    for pid in "${pids[@]}"; do
        for _ in $(seq 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.05; done
        kill -0 "$pid" 2>/dev/null && kill -9 "$pid"
    done
    return 0
}

start() {
    [ "$(id -u)" -eq 0 ] || die "needs root (slurmd runs jobs as their users)"
    for program in munged slurmctld slurmd sbatch; do
        command -v "$program" > /dev/null || [ -x "/usr/sbin/$program" ] \
            || die "$program is missing: install slurm-wlm and munge (make setup)"
    done
    if alive "$dir/slurmctld.pid"; then
        echo "export SLURM_CONF=$conf"; return 0
    fi
    for port in "${ports[@]}"; do  # another SLURM on this machine would take our jobs' messages
        if (exec 3<>"/dev/tcp/127.0.0.1/$port") 2>/dev/null; then
            echo "slurm_local: port $port is in use (another slurmctld or slurmd?)" >&2; exit 3
        fi
    done
    mkdir -p "$dir/state" "$dir/spool" "$dir/munge"
    chmod 755 "$dir"  # the munge user must reach its socket inside
    chown munge:munge "$dir/munge" && chmod 755 "$dir/munge"  # munged: its socket directory open to all
    if [ ! -s "$dir/munge/munge.key" ]; then
        dd if=/dev/urandom bs=1 count=1024 of="$dir/munge/munge.key" status=none
        chown munge:munge "$dir/munge/munge.key" && chmod 400 "$dir/munge/munge.key"
    fi
    runuser -u munge -- /usr/sbin/munged --key-file="$dir/munge/munge.key" \
        --socket="$dir/munge/munge.socket" --pid-file="$dir/munge/munged.pid" \
        --log-file="$dir/munge/munged.log" --seed-file="$dir/munge/munged.seed"

    host=$(hostname -s)
    # the node as slurmd sees it (CPUs, sockets, cores, memory), so the two never disagree
    node=$(/usr/sbin/slurmd -C | head -1 | sed "s/^NodeName=[^ ]*/NodeName=$host/")
    cat > "$conf" <<EOF
# Written by setup/slurm_local.sh: a one-node cluster on localhost.
ClusterName=brake-shock-local
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=${ports[0]}
SlurmdPort=${ports[1]}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$dir/munge/munge.socket
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
# the default delay holds each wave of dependent jobs back by seconds
SchedulerParameters=batch_sched_delay=0
MpiDefault=none
MailProg=/bin/true
ReturnToService=2
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
# no accounting: finished jobs stay in scontrol's view this long (s)
MinJobAge=900
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
$node NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
    export SLURM_CONF=$conf
    # -c: a fresh state, no jobs from an earlier cluster in DIR; a daemon that cannot start (slurmd
    # without a cgroup file system, say) is named with the end of its log
    /usr/sbin/slurmctld -c || { stop; die "slurmctld did not start: $(tail -n 3 "$dir/slurmctld.log" 2>/dev/null)"; }
    /usr/sbin/slurmd -N "$host" || { stop; die "slurmd did not start: $(tail -n 3 "$dir/slurmd.log" 2>/dev/null)"; }
    for _ in $(seq 100); do
        state=$(sinfo -h -n "$host" -o %T 2>/dev/null || true)
        [ "$state" = idle ] && { echo "export SLURM_CONF=$conf"; return 0; }
        sleep 0.1
    done
    stop
    die "the node did not become idle in 10 s (node state '${state:-none}'; logs in $dir)"
}

case $command in
    start) start ;;
    stop) stop ;;
    *) echo "usage: $0 start|stop [DIR]" >&2; exit 2 ;;
esac
