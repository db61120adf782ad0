# A neuroquad sweep as a Kubernetes Indexed Job: each pod is one shard. `--shard auto` reads
# the pod's index from JOB_COMPLETION_INDEX (set by Kubernetes for completionMode: Indexed)
# and the number of shards from NEUROQUAD_SHARD_COUNT, which must equal `completions`
# (Kubernetes does not tell a pod how many there are). Every pod writes its shard folder to a
# shared volume; run merge-job.yaml when this Job has succeeded:
#   kubectl apply -f sweep-job.yaml
#   kubectl wait --for=condition=complete job/neuroquad-sweep --timeout=24h
#   kubectl apply -f merge-job.yaml
# A pod that is restarted (backoffLimitPerIndex) resumes from its journal (--resume).
apiVersion: batch/v1
kind: Job
metadata:
  name: neuroquad-sweep
spec:
  completionMode: Indexed
  completions: 4
  parallelism: 4
  backoffLimitPerIndex: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: neuroquad:latest        # an image with the `neuroquad` binary on PATH
          env:
            - name: NEUROQUAD_SHARD_COUNT
              value: "4"                 # = completions
            - name: RAYON_NUM_THREADS
              value: "2"                 # = the CPU request
          command: ["/bin/sh", "-c"]
          args:
            - >-
              exec neuroquad sweep circle_wind --runs 200
              --vary plant.cd=0.01..0.1 --vary wind.mean_speed_m_s=0..5
              --controller neural-smc --controller se3
              --shard auto --resume --no-figures
              --out /sweep/shard-$JOB_COMPLETION_INDEX
          resources:
            requests: { cpu: "2", memory: 256Mi }
            limits: { memory: 512Mi }
          volumeMounts:
            - { name: sweep, mountPath: /sweep }
      volumes:
        - name: sweep
          persistentVolumeClaim:
            claimName: neuroquad-sweep   # ReadWriteMany, shared by every pod
