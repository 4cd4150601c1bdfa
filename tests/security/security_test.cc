// The shared lab server, end to end: the real laminate-server binary on
// loopback, its SQLite file, tokens made with its own `token` command.
#include <dirent.h>
#include <httplib.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <thread>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_replace.h"
#include "google/protobuf/any.pb.h"
#include "google/protobuf/duration.pb.h"
#include "google/protobuf/unknown_field_set.h"
#include "gtest/gtest.h"
#include "tests/security/security_fixture.h"

namespace laminate::testing {
namespace {

using v1::Job;

httplib::Headers Bearer(const std::string& token) {
  return {{"Authorization", "Bearer " + token}};
}

std::string SceneJson(double velocity) {
  // The scene of SceneRequest in the Protobuf JSON mapping (enough fields
  // for a valid submission).
  return absl::StrCat(
      R"({"scene":{"name":"rest","materials":[{"name":"yarn","law":"ELASTIC",)"
      R"("elastic_modulus_pa":74e9,"density_kg_m3":1440}],"plies":[{"kind":"WOVEN",)"
      R"("fibre_material":0,"element_length_m":1e-3,"areal_density_kg_m2":0.2,)"
      R"("fibre_mass_fraction":1.0}],"target":{"size_x_m":0.02,"size_y_m":0.02,)"
      R"("clamped_edges":["X_MIN","X_MAX","Y_MIN","Y_MAX"]},"symmetry":"QUARTER",)"
      R"("projectile":{"diameter_m":5e-3,"mass_kg":3.5e-3,"velocity_m_s":)",
      velocity, R"(},"controls":{"end_time_s":5e-6}}})");
}

// ------------------------------------------------------------ tokens

TEST_F(SecurityTest, NoOrBadTokenIsUnauthenticated) {
  const std::string alice = CreateToken("alice");
  StartServer({});
  v1::ListJobsRequest list;
  v1::ListJobsResponse listed;
  grpc::Status s = Jobs()->ListJobs(Context("").get(), list, &listed);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_TRUE(absl::StrContains(s.error_message(), "missing bearer token")) << s.error_message();
  // A well-formed but unknown token, a truncated one, another scheme.
  std::string forged = alice;
  forged.back() = forged.back() == '0' ? '1' : '0';
  for (const std::string& bad : {forged, alice.substr(0, alice.size() - 1), std::string("x")}) {
    s = Jobs()->ListJobs(Context(bad).get(), list, &listed);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::UNAUTHENTICATED) << bad;
    EXPECT_EQ(s.error_message(), "invalid or revoked token");
  }
  {
    grpc::ClientContext ctx;
    ctx.AddMetadata("authorization", "Basic " + alice);
    s = Jobs()->ListJobs(&ctx, list, &listed);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::UNAUTHENTICATED);
  }
  EXPECT_TRUE(Jobs()->ListJobs(Context(alice).get(), list, &listed).ok());
  // WorkerService wants a worker token; JobService refuses one.
  v1::LeaseJobRequest lease;
  v1::LeaseJobResponse leased;
  EXPECT_EQ(Workers()->LeaseJob(Context("").get(), lease, &leased).error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(Workers()->LeaseJob(Context(alice).get(), lease, &leased).error_code(),
            grpc::StatusCode::PERMISSION_DENIED);
  const std::string worker = CreateToken("w1", "--worker");
  EXPECT_EQ(Jobs()->ListJobs(Context(worker).get(), list, &listed).error_code(),
            grpc::StatusCode::PERMISSION_DENIED);

  httplib::Client http("127.0.0.1", server_->http_port());
  auto res = http.Get("/v1/jobs");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 401);
  EXPECT_TRUE(absl::StrContains(res->body, "UNAUTHENTICATED")) << res->body;
  res = http.Get("/v1/jobs", Bearer(forged));
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 401);
  res = http.Get("/v1/jobs", Bearer(alice));
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200) << res->body;
  // Health and metrics stay open (no job data in them).
  res = http.Get("/healthz");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
}

TEST_F(SecurityTest, RevokedTokensAreRefusedAtTheNextCall) {
  const std::string alice = CreateToken("alice");
  const std::string bob = CreateToken("bob");
  StartServer({});
  v1::ListJobsRequest list;
  v1::ListJobsResponse listed;
  ASSERT_TRUE(Jobs()->ListJobs(Context(alice).get(), list, &listed).ok());
  ASSERT_TRUE(Jobs()->ListJobs(Context(bob).get(), list, &listed).ok());
  // By id (the public part of the token: lmt_<id>_<secret>), beside the
  // running server.
  const std::string alice_id = alice.substr(4, 16);
  CommandResult r = TokenCommand({"revoke", alice_id});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(Jobs()->ListJobs(Context(alice).get(), list, &listed).error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_TRUE(Jobs()->ListJobs(Context(bob).get(), list, &listed).ok());
  r = TokenCommand({"revoke", "--user", "bob"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(Jobs()->ListJobs(Context(bob).get(), list, &listed).error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  // The list shows ids and users, never a token.
  r = TokenCommand({"list"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(absl::StrContains(r.out, alice_id)) << r.out;
  EXPECT_TRUE(absl::StrContains(r.out, "bob"));
  EXPECT_FALSE(absl::StrContains(r.out, alice.substr(21)));
  EXPECT_FALSE(absl::StrContains(r.out, "lmt_"));
}

TEST_F(SecurityTest, TheDatabaseHoldsOnlySaltedHashes) {
  std::vector<std::string> tokens;
  for (const char* user : {"alice", "bob", "carol"}) tokens.push_back(CreateToken(user));
  tokens.push_back(CreateToken("root", "--admin"));
  StartServer({});
  v1::ListJobsRequest list;
  v1::ListJobsResponse listed;
  for (const std::string& t : tokens) ASSERT_TRUE(Jobs()->ListJobs(Context(t).get(), list, &listed).ok());
  StopServer();
  std::string bytes = ReadWholeFile(db_) + ReadWholeFile(db_ + "-wal");
  ASSERT_GT(bytes.size(), 0u);
  for (const std::string& t : tokens) {
    const std::string id = t.substr(4, 16), secret = t.substr(21);
    ASSERT_EQ(secret.size(), 64u);
    // The control: the search does find what is stored (the public id).
    EXPECT_TRUE(absl::StrContains(bytes, id)) << id;
    EXPECT_FALSE(absl::StrContains(bytes, secret)) << "token secret stored in the database";
    EXPECT_FALSE(absl::StrContains(bytes, secret.substr(0, 16)));
  }
}

// ------------------------------------------------------------ isolation

TEST_F(SecurityTest, UsersSeeOnlyTheirOwnJobsAndOthersIdsReadAsUnknown) {
  const std::string alice = CreateToken("alice");
  const std::string bob = CreateToken("bob");
  const std::string root = CreateToken("root", "--admin");
  StartServer({});
  v1::SubmitJobRequest req = SceneRequest(101);
  req.set_request_id("same-id");
  const Job a = SubmitOk(alice, req);
  ASSERT_EQ(a.state(), Job::QUEUED);
  EXPECT_EQ(a.owner(), "alice");
  const std::string unknown = "j-0000000000000000";

  // Bob: every call on alice's id answers exactly as for an unknown id.
  auto expect_hidden = [&](const grpc::Status& on_a, const grpc::Status& on_unknown,
                           const char* what) {
    EXPECT_EQ(on_a.error_code(), grpc::StatusCode::NOT_FOUND) << what << ": " << on_a.error_message();
    EXPECT_EQ(on_unknown.error_code(), grpc::StatusCode::NOT_FOUND) << what;
    EXPECT_EQ(absl::StrReplaceAll(on_a.error_message(), {{a.id(), "ID"}}),
              absl::StrReplaceAll(on_unknown.error_message(), {{unknown, "ID"}}))
        << what;
  };
  {
    Job j;
    expect_hidden(Get(bob, a.id(), &j), Get(bob, unknown, &j), "GetJob");
  }
  {
    v1::CancelJobRequest c1, c2;
    c1.set_id(a.id());
    c2.set_id(unknown);
    Job j;
    grpc::Status s1 = Jobs()->CancelJob(Context(bob).get(), c1, &j);
    grpc::Status s2 = Jobs()->CancelJob(Context(bob).get(), c2, &j);
    expect_hidden(s1, s2, "CancelJob");
  }
  {
    v1::DeleteJobRequest d1, d2;
    d1.set_id(a.id());
    d2.set_id(unknown);
    v1::DeleteJobResponse r;
    grpc::Status s1 = Jobs()->DeleteJob(Context(bob).get(), d1, &r);
    grpc::Status s2 = Jobs()->DeleteJob(Context(bob).get(), d2, &r);
    expect_hidden(s1, s2, "DeleteJob");
  }
  {
    v1::GetResultRequest g1, g2;
    g1.set_id(a.id());
    g2.set_id(unknown);
    v1::GetResultResponse r;
    grpc::Status s1 = Jobs()->GetResult(Context(bob).get(), g1, &r);
    grpc::Status s2 = Jobs()->GetResult(Context(bob).get(), g2, &r);
    expect_hidden(s1, s2, "GetResult");
  }
  auto watch = [&](const std::string& token, const std::string& id) {
    v1::WatchJobRequest w;
    w.set_id(id);
    auto ctx = Context(token);
    auto reader = Jobs()->WatchJob(ctx.get(), w);
    v1::JobEvent e;
    int events = 0;
    while (reader->Read(&e)) ++events;
    grpc::Status s = reader->Finish();
    EXPECT_EQ(events, 0);
    return s;
  };
  expect_hidden(watch(bob, a.id()), watch(bob, unknown), "WatchJob");
  auto series = [&](const std::string& token, const std::string& id) {
    v1::GetTimeSeriesRequest r;
    r.set_id(id);
    auto ctx = Context(token);
    auto reader = Jobs()->GetTimeSeries(ctx.get(), r);
    v1::TimeSeriesChunk c;
    while (reader->Read(&c)) {
    }
    return reader->Finish();
  };
  expect_hidden(series(bob, a.id()), series(bob, unknown), "GetTimeSeries");
  v1::ListJobsRequest list;
  v1::ListJobsResponse listed;
  ASSERT_TRUE(Jobs()->ListJobs(Context(bob).get(), list, &listed).ok());
  EXPECT_EQ(listed.jobs_size(), 0);
  // Request ids are per user: bob's "same-id" is a job of his own.
  const Job b = SubmitOk(bob, req);
  EXPECT_NE(b.id(), a.id());
  EXPECT_EQ(b.owner(), "bob");
  ASSERT_TRUE(Jobs()->ListJobs(Context(alice).get(), list, &listed).ok());
  ASSERT_EQ(listed.jobs_size(), 1);
  EXPECT_EQ(listed.jobs(0).id(), a.id());

  // REST: the same 404s.
  httplib::Client http("127.0.0.1", server_->http_port());
  for (const std::string& path : {"/v1/jobs/" + a.id(), "/v1/jobs/" + a.id() + "/result",
                                  "/v1/jobs/" + a.id() + "/timeseries",
                                  "/v1/jobs/" + a.id() + "/events"}) {
    auto res = http.Get(path, Bearer(bob));
    ASSERT_TRUE(res) << path;
    EXPECT_EQ(res->status, 404) << path << " " << res->body;
  }
  auto res = http.Post("/v1/jobs/" + a.id() + ":cancel", Bearer(bob), "{}", "application/json");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 404) << res->body;
  res = http.Delete("/v1/jobs/" + a.id(), Bearer(bob));
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 404) << res->body;
  res = http.Get("/v1/jobs/" + a.id(), Bearer(alice));
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200) << res->body;

  // The admin sees both and may cancel alice's job.
  ASSERT_TRUE(Jobs()->ListJobs(Context(root).get(), list, &listed).ok());
  EXPECT_EQ(listed.jobs_size(), 2);
  v1::CancelJobRequest cancel;
  cancel.set_id(a.id());
  Job cancelled;
  ASSERT_TRUE(Jobs()->CancelJob(Context(root).get(), cancel, &cancelled).ok());
  EXPECT_EQ(cancelled.state(), Job::CANCELLED);
  Job seen;
  ASSERT_TRUE(Get(alice, a.id(), &seen).ok());
  EXPECT_EQ(seen.state(), Job::CANCELLED);
  // Bob still cannot delete it; alice can.
  v1::DeleteJobRequest del;
  del.set_id(a.id());
  v1::DeleteJobResponse deleted;
  EXPECT_EQ(Jobs()->DeleteJob(Context(bob).get(), del, &deleted).error_code(),
            grpc::StatusCode::NOT_FOUND);
  EXPECT_TRUE(Jobs()->DeleteJob(Context(alice).get(), del, &deleted).ok());
}

TEST_F(SecurityTest, AWorkerTouchesOnlyTheJobItLeased) {
  const std::string alice = CreateToken("alice");
  const std::string w1 = CreateToken("w1", "--worker");
  const std::string w2 = CreateToken("w2", "--worker");
  StartServer({});
  const Job a = SubmitOk(alice, SceneRequest(102));
  const v1::Lease lease = Lease(w1);
  ASSERT_EQ(lease.job_id(), a.id());
  v1::HeartbeatRequest hb;
  hb.set_worker_id("w2");
  hb.set_job_id(lease.job_id());
  hb.set_token(lease.token());
  v1::HeartbeatResponse hbr;
  // Another worker token with the right fencing token: refused.
  grpc::Status s = Workers()->Heartbeat(Context(w2).get(), hb, &hbr);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_TRUE(absl::StrContains(s.error_message(), "not leased to this worker token"))
      << s.error_message();
  v1::CompleteJobRequest complete;
  complete.set_job_id(lease.job_id());
  complete.set_token(lease.token());
  complete.set_error("forged");
  v1::CompleteJobResponse done;
  EXPECT_EQ(Workers()->CompleteJob(Context(w2).get(), complete, &done).error_code(),
            grpc::StatusCode::FAILED_PRECONDITION);
  // The holder is fine.
  EXPECT_TRUE(Workers()->Heartbeat(Context(w1).get(), hb, &hbr).ok());
  Job j;
  ASSERT_TRUE(Get(alice, a.id(), &j).ok());
  EXPECT_EQ(j.state(), Job::RUNNING);
}

// ------------------------------------------------------------ TLS

// The local worker reaches a TLS server over its loopback port with the
// token it got through its environment; a plaintext client is refused;
// HTTPS works with the CA and not without TLS.
TEST_F(SecurityTest, TlsRoundTripAndPlaintextRefused) {
  TestCertificates certs;
  ASSERT_TRUE(MakeCertificates(dir_.path(), &certs)) << "openssl failed";
  const std::string alice = CreateToken("alice");
  StartServer({"--workers", "1", "--tls-cert", certs.server_cert, "--tls-key", certs.server_key});
  grpc::SslCredentialsOptions ssl;
  ssl.pem_root_certs = ReadWholeFile(certs.ca);
  auto tls = grpc::CreateChannel(server_->grpc_address(), grpc::SslCredentials(ssl));
  auto jobs = v1::JobService::NewStub(tls);
  v1::Job job;
  ASSERT_TRUE(jobs->SubmitJob(Context(alice).get(), SceneRequest(103), &job).ok());
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (job.state() != Job::SUCCEEDED && job.state() != Job::FAILED &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    v1::GetJobRequest get;
    get.set_id(job.id());
    get.set_omit_scene(true);
    ASSERT_TRUE(jobs->GetJob(Context(alice).get(), get, &job).ok());
  }
  EXPECT_EQ(job.state(), Job::SUCCEEDED) << job.error();

  // Plaintext to the TLS port: no answer.
  v1::ListJobsRequest list;
  v1::ListJobsResponse listed;
  auto ctx = Context(alice);
  ctx->set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(3));
  grpc::Status plain = Jobs()->ListJobs(ctx.get(), list, &listed);
  EXPECT_FALSE(plain.ok());
  EXPECT_NE(plain.error_code(), grpc::StatusCode::UNAUTHENTICATED);

  // The local worker: token in its environment, not its command line.
  int workers_seen = 0;
  if (DIR* proc = opendir("/proc")) {
    while (dirent* e = readdir(proc)) {
      const std::string pid = e->d_name;
      if (pid.find_first_not_of("0123456789") != std::string::npos) continue;
      std::string stat = ReadWholeFile("/proc/" + pid + "/stat");
      size_t close_paren = stat.rfind(')');
      if (close_paren == std::string::npos) continue;
      int ppid = 0;
      std::sscanf(stat.c_str() + close_paren + 2, "%*c %d", &ppid);
      if (ppid != server_->pid()) continue;
      const std::string cmdline = ReadWholeFile("/proc/" + pid + "/cmdline");
      if (!absl::StrContains(cmdline, "laminate-worker")) continue;
      ++workers_seen;
      EXPECT_FALSE(absl::StrContains(cmdline, "lmt_")) << "token on a worker's command line";
      EXPECT_TRUE(absl::StrContains(ReadWholeFile("/proc/" + pid + "/environ"),
                                    "LAMINATE_TOKEN=lmt_"));
    }
    closedir(proc);
  }
  EXPECT_EQ(workers_seen, 1);

  httplib::SSLClient https("127.0.0.1", server_->http_port());
  https.set_ca_cert_path(certs.ca.c_str());
  https.enable_server_certificate_verification(true);
  auto res = https.Get("/v1/jobs/" + job.id(), Bearer(alice));
  ASSERT_TRUE(res) << httplib::to_string(res.error());
  EXPECT_EQ(res->status, 200);
  EXPECT_TRUE(absl::StrContains(res->body, job.id()));
  httplib::Client http("127.0.0.1", server_->http_port());
  http.set_connection_timeout(3);
  http.set_read_timeout(3);
  auto plain_res = http.Get("/v1/jobs", Bearer(alice));
  EXPECT_TRUE(!plain_res || plain_res->status == 400) << plain_res->status;
}

// laminatectl and an external laminate-worker against a TLS server with
// --auth: the token from the environment, the CA from --tls-ca.
TEST_F(SecurityTest, LaminatectlAndARemoteWorkerUseTokenAndTls) {
  TestCertificates certs;
  ASSERT_TRUE(MakeCertificates(dir_.path(), &certs)) << "openssl failed";
  const std::string alice = CreateToken("alice");
  const std::string worker = CreateToken("node7", "--worker");
  StartServer({"--tls-cert", certs.server_cert, "--tls-key", certs.server_key});
  const std::string scene_file = dir_.path() + "/scene.json";
  {
    std::ofstream out(scene_file);
    std::string json = SceneJson(140);
    // The scene alone (laminatectl reads a Scene, not a request).
    json = json.substr(std::string(R"({"scene":)").size());
    json.pop_back();
    out << json;
  }
  const std::string server = server_->grpc_address();
  CommandResult submit = RunCommand({"/usr/bin/env", "LAMINATE_TOKEN=" + alice, LAMINATE_CTL_PATH,
                                     "--server", server, "--tls-ca", certs.ca, "--json", "submit",
                                     scene_file});
  ASSERT_EQ(submit.exit_code, 0) << submit.out << submit.err;
  EXPECT_TRUE(absl::StrContains(submit.out, "\"owner\": \"alice\"")) << submit.out;
  // No token: refused, and laminatectl says so.
  CommandResult refused = RunCommand({LAMINATE_CTL_PATH, "--server", server, "--tls-ca", certs.ca,
                                      "list"});
  EXPECT_NE(refused.exit_code, 0);
  EXPECT_TRUE(absl::StrContains(refused.out + refused.err, "bearer token"))
      << refused.out << refused.err;
  // The remote worker runs it.
  CommandResult ran = RunCommand({"/usr/bin/env", "LAMINATE_TOKEN=" + worker, LAMINATE_WORKER_PATH,
                                  "--server", server, "--tls-ca", certs.ca, "--once",
                                  "--lease-wait-seconds", "2", "--server-timeout-seconds", "10"},
                                 60);
  EXPECT_EQ(ran.exit_code, 0) << ran.err;
  CommandResult listed = RunCommand({"/usr/bin/env", "LAMINATE_TOKEN=" + alice, LAMINATE_CTL_PATH,
                                     "--server", server, "--tls-ca", certs.ca, "--json", "list"});
  ASSERT_EQ(listed.exit_code, 0) << listed.err;
  EXPECT_TRUE(absl::StrContains(listed.out, "SUCCEEDED")) << listed.out;
}

TEST_F(SecurityTest, ClientCertificatesAreCheckedWhenAsked) {
  TestCertificates certs;
  ASSERT_TRUE(MakeCertificates(dir_.path(), &certs)) << "openssl failed";
  const std::string alice = CreateToken("alice");
  StartServer({"--tls-cert", certs.server_cert, "--tls-key", certs.server_key, "--tls-client-ca",
               certs.ca});
  v1::ListJobsRequest list;
  v1::ListJobsResponse listed;
  grpc::SslCredentialsOptions no_cert;
  no_cert.pem_root_certs = ReadWholeFile(certs.ca);
  auto ctx = Context(alice);
  ctx->set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(3));
  EXPECT_FALSE(v1::JobService::NewStub(grpc::CreateChannel(server_->grpc_address(),
                                                           grpc::SslCredentials(no_cert)))
                   ->ListJobs(ctx.get(), list, &listed)
                   .ok());
  grpc::SslCredentialsOptions with_cert = no_cert;
  with_cert.pem_cert_chain = ReadWholeFile(certs.client_cert);
  with_cert.pem_private_key = ReadWholeFile(certs.client_key);
  grpc::Status s = v1::JobService::NewStub(grpc::CreateChannel(server_->grpc_address(),
                                                               grpc::SslCredentials(with_cert)))
                       ->ListJobs(Context(alice).get(), list, &listed);
  EXPECT_TRUE(s.ok()) << s.error_message();

  httplib::SSLClient without("127.0.0.1", server_->http_port());
  without.set_ca_cert_path(certs.ca.c_str());
  without.enable_server_certificate_verification(true);
  without.set_connection_timeout(3);
  auto res = without.Get("/v1/jobs", Bearer(alice));
  EXPECT_FALSE(res && res->status == 200);
  httplib::SSLClient with("127.0.0.1", server_->http_port(), certs.client_cert, certs.client_key);
  with.set_ca_cert_path(certs.ca.c_str());
  with.enable_server_certificate_verification(true);
  res = with.Get("/v1/jobs", Bearer(alice));
  ASSERT_TRUE(res) << httplib::to_string(res.error());
  EXPECT_EQ(res->status, 200);
}

// ------------------------------------------------------------ binding

TEST_F(SecurityTest, NonLoopbackBindIsRefusedWithoutAuthAndTls) {
  struct Case {
    std::vector<std::string> args;
    const char* says;
  };
  const std::vector<Case> cases = {
      {{"--grpc", "0.0.0.0:0", "--http", "127.0.0.1:0"}, "without --auth and without TLS"},
      {{"--grpc", "127.0.0.1:0", "--http", "0.0.0.0:0", "--auth"}, "without TLS"},
      {{"--grpc", "[::]:0", "--http", "127.0.0.1:0", "--tls-cert", "x", "--tls-key", "y"},
       "without --auth"},
  };
  for (const Case& c : cases) {
    std::vector<std::string> argv = {LAMINATE_SERVER_PATH, "--db", db_, "--workers", "0"};
    argv.insert(argv.end(), c.args.begin(), c.args.end());
    CommandResult r = RunCommand(argv, 20);
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_TRUE(absl::StrContains(r.err, "refusing to listen")) << r.err;
    EXPECT_TRUE(absl::StrContains(r.err, c.says)) << r.err;
    EXPECT_TRUE(absl::StrContains(r.err, "--insecure-bind-anywhere")) << r.err;
  }
  // The control: on loopback the same open-mode server starts.
  StartServer({}, /*open=*/true);
  v1::ListJobsRequest list;
  v1::ListJobsResponse listed;
  EXPECT_TRUE(Jobs()->ListJobs(Context("").get(), list, &listed).ok());
}

// ------------------------------------------------------------ limits

TEST_F(SecurityTest, EachLimitAnswersWithItsCodeAndName) {
  const std::string alice = CreateToken("alice");
  const std::string bob = CreateToken("bob");
  const std::string carol = CreateToken("carol");
  StartServer({"--max-queued-per-user", "2", "--max-study-jobs", "1", "--max-nodes", "5000",
               "--max-steps", "100000", "--max-snapshots", "1", "--max-series-rows", "1000",
               "--max-request-bytes", "65536", "--submit-rate", "0"});
  Job j;
  auto expect = [&](const grpc::Status& s, grpc::StatusCode code, const char* name) {
    EXPECT_EQ(s.error_code(), code) << name << ": " << s.error_message();
    EXPECT_TRUE(absl::StrContains(s.error_message(), name)) << s.error_message();
  };
  // Queue per user: alice's third is refused, bob is not affected.
  SubmitOk(alice, SceneRequest(110));
  SubmitOk(alice, SceneRequest(111));
  expect(Submit(alice, SceneRequest(112), &j), grpc::StatusCode::RESOURCE_EXHAUSTED,
         "max_queued_per_user");
  SubmitOk(bob, SceneRequest(112));
  // Study size.
  v1::SubmitJobRequest study = SceneRequest(113);
  study.set_study_id("sweep-1");
  SubmitOk(carol, study);
  study = SceneRequest(114);
  study.set_study_id("sweep-1");
  expect(Submit(carol, study, &j), grpc::StatusCode::RESOURCE_EXHAUSTED, "max_study_jobs");
  // Scene size: nodes, steps, snapshots, series rows.
  v1::SubmitJobRequest big = SceneRequest(115);
  big.mutable_scene()->mutable_target()->set_size_x_m(0.2);
  big.mutable_scene()->mutable_target()->set_size_y_m(0.2);
  expect(Submit(carol, big, &j), grpc::StatusCode::INVALID_ARGUMENT, "max_nodes");
  v1::SubmitJobRequest longer = SceneRequest(116);
  longer.mutable_scene()->mutable_controls()->set_end_time_s(1.0);
  expect(Submit(carol, longer, &j), grpc::StatusCode::INVALID_ARGUMENT, "max_steps");
  v1::SubmitJobRequest snaps = SceneRequest(117);
  snaps.mutable_scene()->mutable_controls()->add_snapshot_times_s(1e-6);
  snaps.mutable_scene()->mutable_controls()->add_snapshot_times_s(2e-6);
  expect(Submit(carol, snaps, &j), grpc::StatusCode::INVALID_ARGUMENT, "max_snapshots");
  v1::SubmitJobRequest rows = SceneRequest(118);
  rows.mutable_scene()->mutable_controls()->set_series_rows(1001);
  expect(Submit(carol, rows, &j), grpc::StatusCode::INVALID_ARGUMENT, "max_series_rows");
  // Request size: gRPC's own check (it names both sizes), and HTTP 413.
  v1::SubmitJobRequest huge = SceneRequest(119);
  huge.mutable_scene()->set_name(std::string(100000, 'n'));
  grpc::Status s = Submit(carol, huge, &j);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << s.error_message();
  EXPECT_TRUE(absl::StrContains(s.error_message(), "65536")) << s.error_message();
  httplib::Client http("127.0.0.1", server_->http_port());
  auto res = http.Post("/v1/jobs", Bearer(carol), std::string(100000, ' ') + SceneJson(120),
                       "application/json");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 413);
  EXPECT_TRUE(absl::StrContains(res->body, "max_request_bytes")) << res->body;
  res = http.Post("/v1/jobs", Bearer(carol), SceneJson(120), "application/json");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200) << res->body;
}

TEST_F(SecurityTest, SubmissionRateLimitGivesRetryInformation) {
  const std::string alice = CreateToken("alice");
  const std::string bob = CreateToken("bob");
  StartServer({"--submit-rate", "0.5", "--submit-burst", "2"});
  SubmitOk(alice, SceneRequest(130));
  SubmitOk(alice, SceneRequest(131));
  Job j;
  auto ctx = Context(alice);
  grpc::Status s = Jobs()->SubmitJob(ctx.get(), SceneRequest(132), &j);
  ASSERT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << s.error_message();
  EXPECT_TRUE(absl::StrContains(s.error_message(), "submit_rate")) << s.error_message();
  // retry-after trailing metadata: about 1 / rate.
  const auto& trailers = ctx->GetServerTrailingMetadata();
  auto it = trailers.find("retry-after");
  ASSERT_NE(it, trailers.end());
  double retry_s = 0;
  ASSERT_TRUE(absl::SimpleAtod(std::string(it->second.data(), it->second.size()), &retry_s));
  EXPECT_GT(retry_s, 0.5);
  EXPECT_LE(retry_s, 2.0);
  // google.rpc.Status { code = 1; message = 2; details = 3 (Any: RetryInfo) }.
  google::protobuf::UnknownFieldSet status;
  ASSERT_TRUE(status.ParseFromString(s.error_details()));
  bool found = false;
  for (int i = 0; i < status.field_count(); ++i) {
    const auto& f = status.field(i);
    if (f.number() == 1) EXPECT_EQ(f.varint(), 8u);  // RESOURCE_EXHAUSTED
    if (f.number() != 3) continue;
    google::protobuf::Any any;
    ASSERT_TRUE(any.ParseFromString(f.length_delimited()));
    EXPECT_EQ(any.type_url(), "type.googleapis.com/google.rpc.RetryInfo");
    google::protobuf::UnknownFieldSet retry_info;
    ASSERT_TRUE(retry_info.ParseFromString(any.value()));
    ASSERT_EQ(retry_info.field_count(), 1);
    google::protobuf::Duration delay;
    ASSERT_TRUE(delay.ParseFromString(retry_info.field(0).length_delimited()));
    EXPECT_NEAR(delay.seconds() + delay.nanos() * 1e-9, retry_s, 0.01);
    found = true;
  }
  EXPECT_TRUE(found) << "no RetryInfo in the status details";
  // Per user: bob still has his burst.
  SubmitOk(bob, SceneRequest(133));
  // REST: 429 with Retry-After in whole seconds.
  httplib::Client http("127.0.0.1", server_->http_port());
  auto res = http.Post("/v1/jobs", Bearer(alice), SceneJson(134), "application/json");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 429) << res->body;
  ASSERT_TRUE(res->has_header("Retry-After"));
  int retry_after = 0;
  ASSERT_TRUE(absl::SimpleAtoi(res->get_header_value("Retry-After"), &retry_after));
  EXPECT_GE(retry_after, 1);
  EXPECT_LE(retry_after, 2);
  EXPECT_TRUE(absl::StrContains(res->body, "submit_rate")) << res->body;
}

// ------------------------------------------------------------ scheduling

TEST_F(SecurityTest, FairShareGivesTheSmallUserAWorkerAtOnce) {
  const std::string alice = CreateToken("alice");
  const std::string bob = CreateToken("bob");
  const std::string worker = CreateToken("w", "--worker");
  StartServer({});
  for (int i = 0; i < 40; ++i) SubmitOk(alice, SceneRequest(200 + i));
  const Job b = SubmitOk(bob, SceneRequest(300));
  // Lease order, not wall time: alice and bob take turns while both have
  // work (alice first: neither was served yet, names break the tie).
  std::vector<std::string> owners;
  for (int i = 0; i < 4; ++i) {
    v1::Lease lease = Lease(worker);
    ASSERT_FALSE(lease.job_id().empty());
    owners.push_back(lease.job_id() == b.id() ? "bob" : "alice");
  }
  EXPECT_EQ(owners, (std::vector<std::string>{"alice", "bob", "alice", "alice"}));
}

TEST_F(SecurityTest, TurnsSurviveARestart) {
  const std::string alice = CreateToken("alice");
  const std::string bob = CreateToken("bob");
  const std::string worker = CreateToken("w", "--worker");
  StartServer({});
  for (int i = 0; i < 5; ++i) SubmitOk(alice, SceneRequest(210 + i));
  ASSERT_FALSE(Lease(worker).job_id().empty());  // alice's turn
  StopServer();
  StartServer({});
  // After the restart, bob's new job is next: alice was served last.
  const Job b = SubmitOk(bob, SceneRequest(310));
  EXPECT_EQ(Lease(worker).job_id(), b.id());
}

TEST_F(SecurityTest, PriorityOrdersAUsersJobsAndStudiesShareTheirTurn) {
  const std::string alice = CreateToken("alice");
  const std::string worker = CreateToken("w", "--worker");
  StartServer({});
  std::vector<std::string> loose, study;
  for (int i = 0; i < 3; ++i) loose.push_back(SubmitOk(alice, SceneRequest(400 + i)).id());
  v1::SubmitJobRequest urgent = SceneRequest(410);
  urgent.set_priority(5);
  const std::string top = SubmitOk(alice, urgent).id();
  for (int i = 0; i < 3; ++i) {
    v1::SubmitJobRequest r = SceneRequest(420 + i);
    r.set_study_id("sweep");
    study.push_back(SubmitOk(alice, r).id());
  }
  v1::SubmitJobRequest low = SceneRequest(430);
  low.set_priority(-1);
  const std::string last = SubmitOk(alice, low).id();
  std::vector<std::string> order;
  for (int i = 0; i < 8; ++i) order.push_back(Lease(worker).job_id());
  // The priority-5 job first; then the study and the loose jobs alternate
  // (each one unit of fairness, oldest first inside; the loose jobs had the
  // last turn, with `top`); the -1 job last.
  EXPECT_EQ(order, (std::vector<std::string>{top, study[0], loose[0], study[1], loose[1],
                                              study[2], loose[2], last}));
}

TEST_F(SecurityTest, RunningLimitPerUserPassesOverAUserAtTheLimit) {
  const std::string alice = CreateToken("alice");
  const std::string bob = CreateToken("bob");
  const std::string worker = CreateToken("w", "--worker");
  StartServer({"--max-running-per-user", "1"});
  const Job a1 = SubmitOk(alice, SceneRequest(500));
  const Job a2 = SubmitOk(alice, SceneRequest(501));
  const Job b1 = SubmitOk(bob, SceneRequest(502));
  const v1::Lease first = Lease(worker);
  EXPECT_EQ(first.job_id(), a1.id());
  EXPECT_EQ(Lease(worker).job_id(), b1.id());
  EXPECT_EQ(Lease(worker).job_id(), "");  // alice's a2 waits: a1 runs
  v1::CompleteJobRequest complete;
  complete.set_job_id(first.job_id());
  complete.set_token(first.token());
  complete.set_error("test: done");
  v1::CompleteJobResponse done;
  ASSERT_TRUE(Workers()->CompleteJob(Context(worker).get(), complete, &done).ok());
  EXPECT_EQ(Lease(worker).job_id(), a2.id());
}

// ------------------------------------------------------------ cache

TEST_F(SecurityTest, CachedResultsAcrossUsersNeverNameTheSourceJob) {
  const std::string alice = CreateToken("alice");
  const std::string bob = CreateToken("bob");
  StartServer({"--workers", "1"});
  Job a = SubmitOk(alice, SceneRequest(600));
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (a.state() != Job::SUCCEEDED && a.state() != Job::FAILED &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    ASSERT_TRUE(Get(alice, a.id(), &a).ok());
  }
  ASSERT_EQ(a.state(), Job::SUCCEEDED) << a.error();
  // Alice's own resubmission names her job; bob's gets the result but not
  // the id.
  const Job a2 = SubmitOk(alice, SceneRequest(600));
  const Job b = SubmitOk(bob, SceneRequest(600));
  EXPECT_TRUE(a2.cached());
  EXPECT_TRUE(b.cached());
  EXPECT_EQ(b.state(), Job::SUCCEEDED);
  auto messages = [&](const std::string& token, const std::string& id) {
    v1::WatchJobRequest w;
    w.set_id(id);
    auto ctx = Context(token);
    auto reader = Jobs()->WatchJob(ctx.get(), w);
    v1::JobEvent e;
    std::string all;
    while (reader->Read(&e)) absl::StrAppend(&all, e.state_change().message(), "\n");
    EXPECT_TRUE(reader->Finish().ok());
    return all;
  };
  EXPECT_TRUE(absl::StrContains(messages(alice, a2.id()), a.id()));
  const std::string bobs = messages(bob, b.id());
  EXPECT_TRUE(absl::StrContains(bobs, "cached")) << bobs;
  EXPECT_FALSE(absl::StrContains(bobs, a.id())) << bobs;
  v1::GetResultRequest gr;
  gr.set_id(b.id());
  v1::GetResultResponse result;
  ASSERT_TRUE(Jobs()->GetResult(Context(bob).get(), gr, &result).ok());
  EXPECT_TRUE(result.cached());
  // With --cache-scope user, carol's identical scene runs itself.
  const std::string carol = CreateToken("carol");
  StopServer();
  StartServer({"--cache-scope", "user"});
  const Job c = SubmitOk(carol, SceneRequest(600));
  EXPECT_FALSE(c.cached());
  EXPECT_EQ(c.state(), Job::QUEUED);
  const Job a3 = SubmitOk(alice, SceneRequest(600));
  EXPECT_TRUE(a3.cached());
}

// A job that waits for another user's identical in-flight job is never
// told that job's id or what its owner did with it.
// A study's REST routes, its event stream (GET /v1/studies/{id}/events)
// included, answer bob exactly as for an unknown id; alice follows hers.
TEST_F(SecurityTest, AnotherUsersStudyAndItsEventsReadAsUnknown) {
  const std::string alice = CreateToken("alice");
  const std::string bob = CreateToken("bob");
  StartServer({});
  const std::string job_body = SceneJson(640);
  const std::string scene = job_body.substr(9, job_body.size() - 10);  // {"scene": X} -> X
  httplib::Client http("127.0.0.1", server_->http_port());
  http.set_read_timeout(30, 0);
  auto submitted = http.Post(
      "/v1/studies", Bearer(alice),
      R"({"study": {"name": "private", "scene": )" + scene + R"(, "velocity_sweep": {"velocities_m_s": [640, 660]}}})",
      "application/json");
  ASSERT_TRUE(submitted);
  ASSERT_EQ(submitted->status, 200) << submitted->body;
  const size_t at = submitted->body.find("\"id\":\"");
  ASSERT_NE(at, std::string::npos) << submitted->body;
  const std::string id = submitted->body.substr(at + 6, submitted->body.find('"', at + 6) - at - 6);
  const std::string unknown = "s-0000000000000000";
  for (const std::string& suffix : {std::string(), std::string("/events")}) {
    auto on_a = http.Get("/v1/studies/" + id + suffix, Bearer(bob));
    auto on_unknown = http.Get("/v1/studies/" + unknown + suffix, Bearer(bob));
    ASSERT_TRUE(on_a && on_unknown) << suffix;
    EXPECT_EQ(on_a->status, 404) << suffix << " " << on_a->body;
    EXPECT_EQ(on_unknown->status, 404) << suffix << " " << on_unknown->body;
    EXPECT_EQ(absl::StrReplaceAll(on_a->body, {{id, "ID"}}),
              absl::StrReplaceAll(on_unknown->body, {{unknown, "ID"}}))
        << suffix;
  }
  // The control: alice's own stream (cancelled first, so that it ends).
  auto cancelled = http.Post("/v1/studies/" + id + ":cancel", Bearer(alice), "{}", "application/json");
  ASSERT_TRUE(cancelled);
  ASSERT_EQ(cancelled->status, 200) << cancelled->body;
  auto events = http.Get("/v1/studies/" + id + "/events", Bearer(alice));
  ASSERT_TRUE(events);
  EXPECT_EQ(events->status, 200) << events->body;
  EXPECT_TRUE(absl::StartsWith(events->get_header_value("Content-Type"), "text/event-stream"));
  EXPECT_TRUE(absl::StrContains(events->body, "id: 1\nevent: state\n")) << events->body;
  EXPECT_TRUE(absl::StrContains(events->body, "\"state\":\"CANCELLED\"")) << events->body;
}

TEST_F(SecurityTest, FollowingAnotherUsersJobNamesNeitherTheJobNorItsFate) {
  const std::string alice = CreateToken("alice");
  const std::string bob = CreateToken("bob");
  StartServer({});
  const Job a = SubmitOk(alice, SceneRequest(650));
  const Job b = SubmitOk(bob, SceneRequest(650));
  ASSERT_EQ(b.state(), Job::QUEUED);
  v1::CancelJobRequest cancel;
  cancel.set_id(a.id());
  Job cancelled;
  ASSERT_TRUE(Jobs()->CancelJob(Context(alice).get(), cancel, &cancelled).ok());
  v1::CancelJobRequest cancel_b;
  cancel_b.set_id(b.id());
  ASSERT_TRUE(Jobs()->CancelJob(Context(bob).get(), cancel_b, &cancelled).ok());
  v1::WatchJobRequest w;
  w.set_id(b.id());
  auto ctx = Context(bob);
  auto reader = Jobs()->WatchJob(ctx.get(), w);
  v1::JobEvent e;
  std::string all;
  while (reader->Read(&e)) absl::StrAppend(&all, e.state_change().message(), "\n");
  ASSERT_TRUE(reader->Finish().ok());
  // The control: bob's job did follow (and was released when alice's ended).
  EXPECT_TRUE(absl::StrContains(all, "waiting for an identical job")) << all;
  EXPECT_TRUE(absl::StrContains(all, "this one runs itself")) << all;
  EXPECT_FALSE(absl::StrContains(all, a.id())) << all;
  EXPECT_FALSE(absl::StrContains(all, "CANCELLED;")) << all;
}

// ------------------------------------------------------------ open mode

TEST_F(SecurityTest, OpenModeOnLoopbackNeedsNoToken) {
  StartServer({"--workers", "1"}, /*open=*/true);
  Job j = SubmitOk("", SceneRequest(700));
  EXPECT_EQ(j.owner(), "local");
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (j.state() != Job::SUCCEEDED && j.state() != Job::FAILED &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    ASSERT_TRUE(Get("", j.id(), &j).ok());
  }
  EXPECT_EQ(j.state(), Job::SUCCEEDED) << j.error();
}

}  // namespace
}  // namespace laminate::testing
