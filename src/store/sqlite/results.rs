//! The results of succeeded jobs on SQLite: index and envelopes (JSON, once) and the
//! series (one BLOB per column).

use uuid::Uuid;

use super::SqliteStore;
use crate::store::{StoreError, StoredColumn, StoredSeries, blob};

#[derive(sqlx::FromRow)]
struct SeriesRow {
    unit: String,
    t: Vec<u8>,
}

#[derive(sqlx::FromRow)]
struct ColumnRow {
    label: String,
    probe: Option<String>,
    samples: Vec<u8>,
}

impl SqliteStore {
    /// The body of `GET /v1/jobs/{id}/results` (JSON text), once stored.
    pub(crate) async fn results_index(&self, id: Uuid) -> Result<Option<String>, StoreError> {
        Ok(
            sqlx::query_scalar("SELECT results FROM results WHERE job_id = ?1")
                .bind(id.to_string())
                .fetch_optional(&self.pool)
                .await?,
        )
    }

    /// The body of `GET /v1/jobs/{id}/envelopes` (JSON text), once stored.
    pub(crate) async fn envelopes(&self, id: Uuid) -> Result<Option<String>, StoreError> {
        Ok(
            sqlx::query_scalar("SELECT envelopes FROM results WHERE job_id = ?1")
                .bind(id.to_string())
                .fetch_optional(&self.pool)
                .await?,
        )
    }

    /// One stored series with all its columns, if the job has it.
    pub(crate) async fn series(
        &self,
        id: Uuid,
        name: &str,
    ) -> Result<Option<StoredSeries>, StoreError> {
        let id = id.to_string();
        // One read transaction: the head and its columns are one snapshot.
        let mut conn = self.pool.begin().await?;
        let Some(head): Option<SeriesRow> =
            sqlx::query_as("SELECT unit, t FROM series WHERE job_id = ?1 AND name = ?2")
                .bind(id.clone())
                .bind(name.to_owned())
                .fetch_optional(&mut *conn)
                .await?
        else {
            return Ok(None);
        };
        let rows: Vec<ColumnRow> = sqlx::query_as(
            "SELECT label, probe, samples FROM series_columns \
             WHERE job_id = ?1 AND name = ?2 ORDER BY position",
        )
        .bind(id)
        .bind(name.to_owned())
        .fetch_all(&mut *conn)
        .await?;
        let t = blob::decode(&head.t)?;
        let columns = rows
            .into_iter()
            .map(|r| {
                Ok(StoredColumn {
                    label: r.label,
                    probe: r.probe.as_deref().map(serde_json::from_str).transpose()?,
                    values: blob::decode_column(&r.samples, t.len())?,
                })
            })
            .collect::<Result<Vec<_>, StoreError>>()?;
        conn.commit().await?;
        Ok(Some(StoredSeries {
            name: name.to_owned(),
            unit: head.unit,
            t,
            columns,
        }))
    }
}
