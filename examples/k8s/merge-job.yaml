# Joins the shards written by sweep-job.yaml into the files one machine would have written
# (/sweep/merged/sweep.csv, sweep.json, timing.json, figures/). Apply it once the Indexed Job
# has completed (`kubectl wait --for=condition=complete job/neuroquad-sweep`); `neuroquad
# merge` refuses (exit 2) a missing, repeated, foreign or edited shard, so a partial sweep
# never merges silently.
apiVersion: batch/v1
kind: Job
metadata:
  name: neuroquad-merge
spec:
  backoffLimit: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: neuroquad:latest
          command: ["/bin/sh", "-c"]
          args: ["exec neuroquad merge /sweep/shard-* --out /sweep/merged"]
          resources:
            requests: { cpu: "1", memory: 256Mi }
          volumeMounts:
            - { name: sweep, mountPath: /sweep }
      volumes:
        - name: sweep
          persistentVolumeClaim:
            claimName: neuroquad-sweep
