# A campaign as a Kubernetes Indexed Job: one pod per shard (JOB_COMPLETION_INDEX is the
# shard index), writing into a shared volume, then a merge Job.
#   kubectl apply -f scenes/campaigns/cluster/kubernetes.yaml
#   kubectl wait --for=condition=complete job/pivot-campaign --timeout=2h
#   kubectl apply -f - <<< "$(sed -n '/^# merge:/,$p' scenes/campaigns/cluster/kubernetes.yaml | sed 's/^# //; 1d')"
# The image holds the repository at /pivot with `pivot` on the PATH; the claim `pivot-out`
# is a ReadWriteMany volume mounted at /pivot/out.
apiVersion: batch/v1
kind: Job
metadata:
  name: pivot-campaign
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: pivot:latest
          workingDir: /pivot
          command: ["pivot", "campaign", "scenes/campaigns/paper-velocity-trocar.toml",
                    "--shard", "auto/8", "--workers", "2", "-q"]
          resources:
            requests: { cpu: "2" }
          volumeMounts:
            - { name: out, mountPath: /pivot/out }
      volumes:
        - name: out
          persistentVolumeClaim: { claimName: pivot-out }
# merge:
# apiVersion: batch/v1
# kind: Job
# metadata:
#   name: pivot-campaign-merge
# spec:
#   template:
#     spec:
#       restartPolicy: Never
#       containers:
#         - name: merge
#           image: pivot:latest
#           workingDir: /pivot
#           command: ["sh", "-c", "pivot campaign merge out/paper-velocity-trocar/shard-*-of-8 --out out/paper-velocity-trocar/merged"]
#           volumeMounts:
#             - { name: out, mountPath: /pivot/out }
#       volumes:
#         - name: out
#           persistentVolumeClaim: { claimName: pivot-out }
