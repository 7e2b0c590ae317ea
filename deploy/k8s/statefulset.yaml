# One diameshd with its RocksDB on a PersistentVolumeClaim. Keep replicas at
# 1: each pod has its own database, so replicas would not share meshes.
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: diamesh
  labels:
    app.kubernetes.io/name: diamesh
spec:
  serviceName: diamesh-headless
  replicas: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: diamesh
  template:
    metadata:
      labels:
        app.kubernetes.io/name: diamesh
    spec:
      # The image's user; fsGroup makes the volume and the token file theirs.
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        fsGroupChangePolicy: OnRootMismatch
        seccompProfile:
          type: RuntimeDefault
      # diameshd drains calls for 2 s on SIGTERM, then closes the database.
      terminationGracePeriodSeconds: 30
      containers:
        - name: diameshd
          image: diamesh:latest
          imagePullPolicy: IfNotPresent
          envFrom:
            - configMapRef:
                name: diamesh-config
          args:
            - --listen=$(DIAMESHD_LISTEN)
            - --data-dir=/data
            - --sync=$(DIAMESHD_SYNC)
            - --max-message-bytes=$(DIAMESHD_MAX_MESSAGE_BYTES)
            - --max-cells=$(DIAMESHD_MAX_CELLS)
            # An empty or missing token file stops diameshd (exit 2): no
            # accidental unauthenticated server.
            - --auth-token-file=/etc/diamesh/auth/token
          ports:
            - name: grpc
              containerPort: 50051
              protocol: TCP
          # grpc.health.v1, which diameshd serves without the bearer token
          # (the probes cannot send one). Opening a large database and
          # loading its meshes can take minutes: the startup probe allows 5.
          startupProbe:
            grpc:
              port: 50051
            periodSeconds: 5
            failureThreshold: 60
          readinessProbe:
            grpc:
              port: 50051
            periodSeconds: 5
            timeoutSeconds: 3
            failureThreshold: 3
          livenessProbe:
            grpc:
              port: 50051
            periodSeconds: 10
            timeoutSeconds: 5
            failureThreshold: 6
          # Starting points: memory grows with the meshes held (up to
          # --max-cells simplices each), so raise the limit for large ones.
          resources:
            requests:
              cpu: 500m
              memory: 1Gi
            limits:
              cpu: "2"
              memory: 4Gi
          # diameshd writes only under /data (deploy/test-image.sh runs the
          # image with a read-only root to check that).
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: data
              mountPath: /data
            - name: auth
              mountPath: /etc/diamesh/auth
              readOnly: true
      volumes:
        - name: auth
          secret:
            secretName: diamesh-auth
            defaultMode: 0440
  volumeClaimTemplates:
    - metadata:
        name: data
        labels:
          app.kubernetes.io/name: diamesh
      spec:
        accessModes: ["ReadWriteOnce"]
        resources:
          requests:
            storage: 10Gi
